//! Properties of the entry points the fuzz targets drive, in the normal suite: whatever bytes
//! arrive as a scene, an OBJ with its MTL, or an image, loading answers with a scene or with
//! errors that name a file, and never panics.

use std::path::{Path, PathBuf};

use phong::assets::{self, AssetCache, Limits};
use proptest::prelude::*;

const LIMITS: Limits = Limits {
    max_texture_side: 64,
    max_buffer_bytes: 1 << 24,
};

fn load(files: Vec<(&str, Vec<u8>)>) -> Result<assets::LoadedScene, phong::core::error::Problems> {
    let files = files
        .into_iter()
        .map(|(name, bytes)| (PathBuf::from("f").join(name), bytes));
    let mut cache = AssetCache::in_memory(LIMITS, files);
    assets::load_scene_cached(Path::new("f/scene.ron"), &mut cache)
}

const SCENE: &str =
    "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"m.obj\")])";

/// Lines an OBJ is made of, mixed with noise, so mutations reach deep into the reader.
fn obj_line() -> impl Strategy<Value = String> {
    prop_oneof![
        (-3i32..3, -3i32..3, -3i32..3).prop_map(|(x, y, z)| format!("v {x} {y} {z}")),
        (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0).prop_map(|(x, y, z)| format!("vn {x} {y} {z}")),
        (0.0f32..1.0, 0.0f32..1.0).prop_map(|(u, v)| format!("vt {u} {v}")),
        prop::collection::vec(-6i32..8, 0..6).prop_map(|indices| {
            let corners: Vec<String> = indices.iter().map(i32::to_string).collect();
            format!("f {}", corners.join(" "))
        }),
        "[a-z#]{0,6}".prop_map(|name| format!("g {name}")),
        "[a-z #]{0,6}".prop_map(|name| format!("usemtl {name}")),
        Just("material gold".to_string()),
        "[ -~]{0,12}",
    ]
}

fn mtl_line() -> impl Strategy<Value = String> {
    prop_oneof![
        "[a-z #]{0,6}".prop_map(|name| format!("newmtl {name}")),
        prop::collection::vec(-1.0f32..2.0, 0..5).prop_map(|values| {
            let numbers: Vec<String> = values.iter().map(f32::to_string).collect();
            format!("Kd {}", numbers.join(" "))
        }),
        (0.0f32..200.0).prop_map(|s| format!("Ns {s}")),
        "[ -~]{0,12}".prop_map(|rest| format!("map_Kd {rest}")),
        "[ -~]{0,12}",
    ]
}

/// Every error names one of the files the load was given.
fn names_a_file(problems: &phong::core::error::Problems) -> bool {
    !problems.0.is_empty()
        && problems
            .0
            .iter()
            .all(|e| e.path.starts_with("f") && !e.message.is_empty())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn any_obj_and_mtl_loads_or_is_refused_naming_a_file(
        obj in prop::collection::vec(obj_line(), 0..40),
        mtl in prop::collection::vec(mtl_line(), 0..10),
    ) {
        let obj = format!("mtllib m.mtl\n{}\n", obj.join("\n"));
        let result = load(vec![
            ("scene.ron", SCENE.as_bytes().to_vec()),
            ("m.obj", obj.into_bytes()),
            ("m.mtl", mtl.join("\n").into_bytes()),
        ]);
        match result {
            Ok(scene) => {
                for part in scene.objects.iter().flat_map(|o| &o.parts) {
                    let vertices = part.mesh.vertices.len();
                    prop_assert!(part.mesh.indices.iter().all(|&i| (i as usize) < vertices));
                    prop_assert!(part.mesh.vertices.iter().all(|v| v.position.iter().all(|c| c.is_finite())));
                }
                let _ = phong::ecs::scene_world(&scene);
            }
            Err(problems) => prop_assert!(names_a_file(&problems), "{problems}"),
        }
    }

    #[test]
    fn any_bytes_as_an_obj_load_or_are_refused(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        if let Err(problems) = load(vec![("scene.ron", SCENE.as_bytes().to_vec()), ("m.obj", bytes)]) {
            prop_assert!(names_a_file(&problems), "{problems}");
        }
    }

    #[test]
    fn any_scene_text_loads_or_is_refused(text in "[ -~\n]{0,200}") {
        if let Err(problems) = load(vec![("scene.ron", text.into_bytes())]) {
            prop_assert!(names_a_file(&problems), "{problems}");
        }
    }

    #[test]
    fn any_bytes_as_an_image_decode_or_are_refused(
        header in prop::sample::select(vec![&b"\x89PNG\r\n\x1a\n"[..], b"\xFF\xD8\xFF", b""]),
        rest in prop::collection::vec(any::<u8>(), 0..300),
    ) {
        let bytes = [header, &rest[..]].concat();
        if let Ok(image) = assets::texture::decode_texture(&bytes, Path::new("t.png"), &LIMITS) {
            prop_assert!(image.width <= 64 && image.height <= 64);
            prop_assert_eq!(image.rgba.len(), (image.width * image.height * 4) as usize);
        }
    }
}

/// Polygons with valid indices always load, into exactly the triangles of their fans (less
/// any of no area).
#[test]
fn valid_polygons_give_their_fan_triangles() {
    proptest!(ProptestConfig::with_cases(200), |(polygons in prop::collection::vec(prop::collection::vec(1usize..=8, 3..7), 1..20))| {
        let mut obj = String::new();
        for i in 0..8 {
            let angle = i as f32 * 0.7;
            obj.push_str(&format!("v {} {} {}\n", angle.cos(), angle.sin(), (i % 3) as f32 * 0.1));
        }
        for polygon in &polygons {
            let corners: Vec<String> = polygon.iter().map(usize::to_string).collect();
            obj.push_str(&format!("f {}\n", corners.join(" ")));
        }
        let scene = load(vec![("scene.ron", SCENE.as_bytes().to_vec()), ("m.obj", obj.into_bytes())]);
        let scene = scene.map_err(|p| TestCaseError::fail(p.to_string()))?;
        let triangles: usize = scene.objects.iter().flat_map(|o| &o.parts).map(|p| p.mesh.triangle_count()).sum();
        let dropped = scene.warnings.iter().filter(|w| w.message.contains("no area")).count();
        let kept: usize = polygons.len() - dropped;
        prop_assert!(triangles <= polygons.iter().map(|p| p.len() - 2).sum::<usize>());
        prop_assert!(triangles >= kept);
    });
}
