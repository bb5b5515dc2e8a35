//! Loading the real files: part names, face and triangle counts, materials; and every parser
//! edge case of the tinyobjloader and tobj test models loads or is refused cleanly.

mod common;

use std::path::Path;

use common::{folder_with, load, repo};
use phong::assets::{self, obj};
use phong::core::material;
use phong::core::material::MaterialSource;
use phong::scene::Groups;

const CORNELL_PARTS: [(&str, usize, usize); 8] = [
    ("floor", 1, 2),
    ("ceiling", 1, 2),
    ("backWall", 1, 2),
    ("rightWall", 1, 2),
    ("leftWall", 1, 2),
    ("shortBox", 6, 12),
    ("tallBox", 6, 12),
    ("light", 1, 2),
];

fn read_obj(path: &Path) -> obj::ObjFile {
    let bytes = std::fs::read(path).unwrap();
    obj::parse_obj(&bytes, path, Groups::Auto).unwrap_or_else(|e| panic!("{e}"))
}

struct PartSummary {
    name: String,
    faces: usize,
    triangles: usize,
    usemtl: Option<String>,
    preset: Option<String>,
}

fn parts_of(path: &Path) -> Vec<PartSummary> {
    let file = read_obj(path);
    file.parts
        .iter()
        .map(|p| PartSummary {
            name: p.name.clone(),
            faces: p.face_count,
            triangles: p.mesh.triangle_count(),
            usemtl: p.usemtl.as_ref().map(|m| m.0.clone()),
            preset: p.preset.as_ref().map(|m| m.name.clone()),
        })
        .collect()
}

#[test]
fn both_cornell_boxes_are_recognised_as_closing_their_groups() {
    for (file, line) in [
        ("assets/cornell_box/CornellBox-Original.obj", 157),
        ("assets/seed/CornellBox-Original.obj", 145),
    ] {
        assert_eq!(
            read_obj(&repo().join(file)).reading,
            obj::Reading::ClosingDetected { line },
            "{file}: its `g tallBox` follows the box's faces and gets none"
        );
    }
}

#[test]
fn mcguire_cornell_box_gives_the_eight_parts_with_their_own_faces_and_materials() {
    let parts = parts_of(&repo().join("assets/cornell_box/CornellBox-Original.obj"));
    assert_eq!(parts.len(), 8);
    for (part, expected) in parts.iter().zip(CORNELL_PARTS) {
        assert_eq!((part.name.as_str(), part.faces, part.triangles), expected);
        assert_eq!(
            part.usemtl.as_deref(),
            Some(expected.0),
            "each part uses the MTL material of its name"
        );
        assert_eq!(part.preset, None);
    }
}

#[test]
fn seed_cornell_box_gives_the_same_parts_and_its_material_lines_pick_presets() {
    let parts = parts_of(&repo().join("assets/seed/CornellBox-Original.obj"));
    let names: Vec<&str> = parts.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        CORNELL_PARTS.map(|p| p.0),
        "the seed has g after its faces, except for the light"
    );
    let presets: Vec<(&str, Option<&str>)> = parts
        .iter()
        .map(|p| (p.name.as_str(), p.preset.as_deref()))
        .collect();
    assert_eq!(
        presets,
        [
            ("floor", None),
            ("ceiling", None),
            ("backWall", Some("chrome")),
            ("rightWall", Some("chrome")),
            ("leftWall", None),
            ("shortBox", Some("ruby")),
            ("tallBox", Some("gold")),
            ("light", None),
        ]
    );
    // The seed's short box has 5 faces (no bottom), its tall box 5 too.
    let faces: Vec<usize> = parts.iter().map(|p| p.faces).collect();
    assert_eq!(faces, [1, 1, 1, 1, 1, 5, 5, 1]);
}

#[test]
fn built_in_scene_applies_the_demo_materials_and_keeps_mtl_colours() {
    let scene = load(&phong::assets::source::builtin_scene_path());
    let parts = &scene.objects[0].parts;
    let by_name = |name: &str| parts.iter().find(|p| p.name == name).unwrap();
    assert_eq!(
        &by_name("backWall").material,
        material::preset("chrome").unwrap()
    );
    assert_eq!(
        &by_name("tallBox").material,
        material::preset("gold").unwrap()
    );
    assert_eq!(
        &by_name("shortBox").material,
        material::preset("ruby").unwrap()
    );
    let left = by_name("leftWall");
    assert_eq!(left.material.diffuse, glam::Vec3::new(0.63, 0.065, 0.05));
    assert!(matches!(left.material_source, MaterialSource::Mtl(_)));
    assert_eq!(
        by_name("rightWall").material.diffuse,
        glam::Vec3::new(0.14, 0.45, 0.091)
    );
    assert_eq!(
        by_name("light").material.emission,
        glam::Vec3::new(17.0, 12.0, 4.0)
    );
    assert!(scene.textures.is_empty());
}

#[test]
fn seed_scene_takes_presets_from_the_obj_material_lines() {
    let scene = load(&repo().join("scenes/seed_cornell_box.ron"));
    let parts = &scene.objects[0].parts;
    let right = parts.iter().find(|p| p.name == "rightWall").unwrap();
    assert_eq!(&right.material, material::preset("chrome").unwrap());
    assert!(
        matches!(
            right.material_source,
            MaterialSource::ObjPresetLine { line: 53, .. }
        ),
        "{:?}",
        right.material_source
    );
}

#[test]
fn shipped_scenes_all_load() {
    for entry in std::fs::read_dir(repo().join("scenes")).unwrap() {
        let path = entry.unwrap().path();
        let scene = load(&path);
        assert!(!scene.objects.is_empty(), "{}", path.display());
    }
}

#[test]
fn materials_scene_shows_all_24_presets() {
    let scene = load(&repo().join("scenes/materials.ron"));
    let mut names: Vec<String> = scene
        .objects
        .iter()
        .flat_map(|o| &o.parts)
        .map(|p| p.material.name.clone())
        .collect();
    names.sort();
    names.dedup();
    assert_eq!(names.len(), 24, "{names:?}");
}

#[test]
fn textured_crates_scene_loads_one_shared_texture() {
    let scene = load(&repo().join("scenes/textured_crates.ron"));
    assert_eq!(scene.textures.len(), 1);
    let texture = &scene.textures[0];
    assert!(texture.width >= 64 && texture.height >= 64);
    assert!(scene.objects.len() >= 3);
    assert!(
        scene
            .objects
            .iter()
            .flat_map(|o| &o.parts)
            .all(|p| p.texture == Some(0) && p.mesh.has_uvs)
    );
}

/// Every model of the two peer loaders' test suites, each as the one object of a scene: it
/// loads, or it is refused with an error naming the file — and nothing panics.
#[test]
fn every_peer_loader_test_model_loads_or_is_refused_clearly() {
    let fixtures = repo().join("tests/fixtures");
    let files = common::files_under(&fixtures, "obj");
    assert!(files.len() >= 45, "found {}", files.len());
    let (mut loaded, mut refused) = (Vec::new(), Vec::new());
    for file in &files {
        let scene_dir = folder_with(&[(
            "scene.ron",
            &format!(
                "Scene(camera: (eye: (0, 0, 5), target: (0, 0, 0)), objects: [(obj: {:?})])",
                file.display().to_string()
            ),
        )]);
        match assets::load_scene(&scene_dir.path().join("scene.ron")) {
            Ok(scene) => {
                for part in scene.objects.iter().flat_map(|o| &o.parts) {
                    for v in &part.mesh.vertices {
                        assert!(
                            v.position.iter().chain(&v.normal).all(|x| x.is_finite()),
                            "{}",
                            file.display()
                        );
                        let length: f32 = v.normal.iter().map(|x| x * x).sum::<f32>().sqrt();
                        assert!(
                            (length - 1.0).abs() < 1e-4,
                            "{}: normal {:?}",
                            file.display(),
                            v.normal
                        );
                    }
                    assert!(
                        part.mesh
                            .indices
                            .iter()
                            .all(|&i| (i as usize) < part.mesh.vertices.len())
                    );
                }
                loaded.push(file);
            }
            Err(problems) => {
                let text = problems.to_string();
                let name = file.file_name().unwrap().to_string_lossy();
                assert!(!problems.0.is_empty());
                assert!(
                    problems.0.iter().all(|p| !p.message.is_empty()),
                    "{name}: empty message"
                );
                assert!(
                    text.contains(".obj")
                        || text.contains(".mtl")
                        || text.contains(".png")
                        || text.contains(".jpg"),
                    "{name}: {text}"
                );
                refused.push((file, text));
            }
        }
    }
    // The clearly broken ones must be among the refused, with the reason.
    let refusal = |name: &str| {
        refused
            .iter()
            .find(|(f, _)| f.file_name().unwrap() == name)
            .map(|(_, text)| text.clone())
            .unwrap_or_else(|| panic!("{name} should be refused"))
    };
    assert!(refusal("invalid_index.obj").contains("invalid_index.obj:12: face vertex '7': vertex index 7 is out of range (6 defined so far)"), "{}", refusal("invalid_index.obj"));
    assert!(
        refusal("test-nan.obj").contains("is not"),
        "{}",
        refusal("test-nan.obj")
    );
    assert!(refusal("issue-140-zero-face-idx.obj").contains("index 0 is invalid"));
    assert!(
        loaded.len() >= 30,
        "only {} of {} loaded",
        loaded.len(),
        files.len()
    );
}

#[test]
fn tobj_cornell_box_with_objects_and_two_mtllibs_loads_by_object_name() {
    let file = read_obj(&repo().join("tests/fixtures/tobj/obj/cornell_box.obj"));
    let names: Vec<&str> = file.parts.iter().map(|p| p.name.as_str()).collect();
    assert!(
        names.contains(&"short_block") && names.contains(&"floor"),
        "{names:?}"
    );
    assert_eq!(file.material_libraries.len(), 2);
}
