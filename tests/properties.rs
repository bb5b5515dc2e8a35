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

/// Every error and warning names one of the files the load was given.
fn names_a_file(problems: &phong::core::error::Problems) -> bool {
    !problems.errors.is_empty()
        && problems
            .errors
            .iter()
            .chain(&problems.warnings)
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
        decodes_within_limits_or_names_its_file(&bytes)?;
    }
}

/// The checks every image gets: decoded, it keeps to the limits and holds all its texels;
/// refused, the error names the file and says why.
fn decodes_within_limits_or_names_its_file(bytes: &[u8]) -> Result<bool, TestCaseError> {
    match assets::texture::decode_texture(bytes, Path::new("t.png"), &LIMITS) {
        Ok(image) => {
            prop_assert!(image.width <= 64 && image.height <= 64);
            prop_assert_eq!(image.rgba.len(), (image.width * image.height * 4) as usize);
            Ok(true)
        }
        Err(refused) => {
            let e = refused.error();
            prop_assert_eq!(&e.path, Path::new("t.png"));
            let says_why = [
                "cannot read texture: ",
                "cannot decode texture: ",
                "texture is ",
            ]
            .iter()
            .any(|why| e.message.starts_with(why) && e.message.len() > why.len());
            prop_assert!(says_why, "{}", e.message);
            Ok(false)
        }
    }
}

/// A real PNG with a few bytes changed: random bytes after a header almost never decode, so
/// these reach the decoded side too, some of them with a damaged size. Both sides are seen.
#[test]
fn a_damaged_png_decodes_within_limits_or_is_refused() {
    let mut png = Vec::new();
    image::RgbaImage::from_fn(40, 24, |x, y| {
        image::Rgba([x as u8 * 6, y as u8 * 10, 128, 255])
    })
    .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
    .unwrap();
    let (decoded, refused) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    proptest!(ProptestConfig::with_cases(300), |(changes in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..3))| {
        let mut bytes = png.clone();
        for (at, value) in &changes {
            let at = at.index(bytes.len());
            bytes[at] = *value;
        }
        let counter = if decodes_within_limits_or_names_its_file(&bytes)? { &decoded } else { &refused };
        counter.set(counter.get() + 1);
    });
    assert!(
        decoded.get() > 0 && refused.get() > 0,
        "{} decoded, {} refused",
        decoded.get(),
        refused.get()
    );
}

/// Polygons with valid indices always load, each (in a group of its own) into at most n - 2
/// triangles whose vector areas add up to the polygon's (Newell's sum, worked out here): a fan
/// and a correct ear clipping of any polygon, planar or not, both do, so a triangle lost, doubled
/// or wound the wrong way shows. Dropped are every polygon of two distinct corners or fewer, and
/// others only when their area is next to nothing (rounding decides a polygon that goes back over
/// itself, such as 1 2 3 2).
#[test]
fn valid_polygons_give_triangles_covering_their_vector_area() {
    proptest!(ProptestConfig::with_cases(300), |(polygons in prop::collection::vec(prop::collection::vec(1usize..=8, 3..9), 1..20))| {
        let mut obj = String::new();
        let mut positions = Vec::new();
        for i in 0..8 {
            let angle = i as f32 * 0.7;
            let position = [angle.cos(), angle.sin(), (i % 3) as f32 * 0.1];
            obj.push_str(&format!("v {} {} {}\n", position[0], position[1], position[2]));
            positions.push(glam::DVec3::from(position.map(f64::from)));
        }
        for (k, polygon) in polygons.iter().enumerate() {
            let corners: Vec<String> = polygon.iter().map(usize::to_string).collect();
            obj.push_str(&format!("g p{k}\nf {}\n", corners.join(" ")));
        }
        let scene = load(vec![("scene.ron", SCENE.as_bytes().to_vec()), ("m.obj", obj.into_bytes())]);
        let scene = scene.map_err(|p| TestCaseError::fail(p.to_string()))?;
        let parts: std::collections::HashMap<&str, &assets::LoadedPart> =
            scene.objects.iter().flat_map(|o| &o.parts).map(|p| (p.name.as_str(), p)).collect();
        for (k, polygon) in polygons.iter().enumerate() {
            let at = |i: usize| positions[polygon[i % polygon.len()] - 1];
            let vector_area: glam::DVec3 =
                (0..polygon.len()).map(|i| at(i).cross(at(i + 1)) / 2.0).sum();
            let distinct = polygon.iter().collect::<std::collections::HashSet<_>>().len();
            let Some(part) = parts.get(format!("p{k}").as_str()) else {
                prop_assert!(vector_area.length() < 1e-6, "face {k} {polygon:?} dropped with area {vector_area}");
                continue;
            };
            prop_assert!(distinct > 2, "face {k} {polygon:?} lies on a line but was kept");
            let mesh = &part.mesh;
            prop_assert!(mesh.triangle_count() <= polygon.len() - 2);
            let corner = |i: u32| glam::Vec3::from(mesh.vertices[i as usize].position).as_dvec3();
            let covered: glam::DVec3 = mesh
                .indices
                .chunks_exact(3)
                .map(|t| (corner(t[1]) - corner(t[0])).cross(corner(t[2]) - corner(t[0])) / 2.0)
                .sum();
            prop_assert!(
                (covered - vector_area).length() < 1e-5,
                "face {k} {polygon:?}: triangles cover {covered}, the polygon {vector_area}"
            );
        }
    });
}
