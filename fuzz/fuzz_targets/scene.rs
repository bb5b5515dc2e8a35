//! Scene files through reading (BOM, UTF-8), RON parsing and validation, as the loader does
//! them: a scene that passes must also sync into a World without panicking.
#![no_main]

use std::path::{Path, PathBuf};

use libfuzzer_sys::fuzz_target;
use phong::assets::{self, AssetCache, Limits};

const QUAD: &[u8] = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng quad\nf 1 2 3 4\n";

fuzz_target!(|data: &[u8]| {
    let files = [
        (PathBuf::from("f/scene.ron"), data.to_vec()),
        (PathBuf::from("f/quad.obj"), QUAD.to_vec()),
    ];
    let mut cache = AssetCache::in_memory(Limits::default(), files);
    if let Ok(scene) = assets::load_scene_cached(Path::new("f/scene.ron"), &mut cache) {
        let _ = phong::ecs::scene_world(&scene);
    }
});
