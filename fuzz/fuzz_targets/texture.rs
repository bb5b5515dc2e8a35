//! Encoded images through the engine's decoder under small limits: a header that declares a
//! huge image must be refused before its pixels are allocated.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use phong::assets::Limits;
use phong::assets::texture::decode_texture;

fuzz_target!(|data: &[u8]| {
    let limits = Limits {
        max_texture_side: 512,
        max_buffer_bytes: 1 << 26,
    };
    let _ = decode_texture(data, Path::new("t.png"), &limits);
});
