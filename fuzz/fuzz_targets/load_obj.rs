//! An OBJ and its MTL, through the engine's whole loader (in memory) and into a World: nothing
//! may panic, hang or run out of memory. The first byte picks how groups are read; a 0xFF byte
//! splits the OBJ from the MTL.
#![no_main]

use std::path::{Path, PathBuf};

use libfuzzer_sys::fuzz_target;
use phong::assets::{self, AssetCache, Limits};

fuzz_target!(|data: &[u8]| {
    let (choice, rest) = data.split_first().unwrap_or((&0, &[]));
    let groups = ["Auto", "Standard", "Closing"][usize::from(*choice) % 3];
    let split = rest.iter().position(|&b| b == 0xFF).unwrap_or(rest.len());
    let mut obj = b"mtllib m.mtl\n".to_vec();
    obj.extend_from_slice(&rest[..split]);
    let mtl = rest.get(split + 1..).unwrap_or_default().to_vec();
    let scene = format!(
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"m.obj\", groups: {groups})])"
    );
    let limits = Limits {
        max_texture_side: 64,
        max_buffer_bytes: 1 << 26,
    };
    let files = [
        (PathBuf::from("f/scene.ron"), scene.into_bytes()),
        (PathBuf::from("f/m.obj"), obj),
        (PathBuf::from("f/m.mtl"), mtl),
    ];
    let mut cache = AssetCache::in_memory(limits, files);
    if let Ok(scene) = assets::load_scene_cached(Path::new("f/scene.ron"), &mut cache) {
        let _ = phong::ecs::scene_world(&scene);
    }
});
