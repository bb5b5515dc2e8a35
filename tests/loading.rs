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
        &*by_name("backWall").material,
        material::preset("chrome").unwrap()
    );
    assert_eq!(
        &*by_name("tallBox").material,
        material::preset("gold").unwrap()
    );
    assert_eq!(
        &*by_name("shortBox").material,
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
    assert_eq!(&*right.material, material::preset("chrome").unwrap());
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
fn bunny_scene_loads_the_whole_scan_as_one_part() {
    // The counts its source gives for Stanford's bun_zipper (assets/bunny/SOURCE.md).
    let scene = load(&repo().join("scenes/bunny.ron"));
    let parts: Vec<_> = scene.objects.iter().flat_map(|o| &o.parts).collect();
    assert_eq!(parts.len(), 1);
    assert_eq!(parts[0].mesh.triangle_count(), 69_451);
    let (lo, hi) = parts[0].mesh.bounds().unwrap();
    assert!(lo.y > 0.03 && hi.y < 0.19, "{lo} {hi}");
}

#[test]
fn the_bare_bunny_smoothed_holds_about_a_vertex_per_position() {
    let scene = load(&common::repo().join("assets/bunny/stanford-bunny.obj"));
    let mesh = &scene.objects[0].parts[0].mesh;
    // 35,947 `v` lines; each triangle corner had a vertex of its own (208,353) before welding.
    let positions = 35_947;
    assert!(
        mesh.vertices.len() as f64 <= 1.1 * positions as f64,
        "{} vertices for {positions} positions",
        mesh.vertices.len()
    );
    assert_eq!(mesh.indices.len(), 69_451 * 3);
}

#[test]
fn a_load_that_draws_nothing_shares_vertices_by_position_and_reports_what_a_drawn_one_does() {
    let bunny = common::repo().join("assets/bunny/stanford-bunny.obj");
    let drawn = load(&bunny);
    let mut cache = assets::AssetCache::drawing_nothing(assets::Limits::default());
    let checked = assets::load_scene_with(&bunny, &mut cache, &Default::default()).unwrap();
    let summary = |scene: &assets::LoadedScene| {
        let parts: Vec<_> = scene.objects[0]
            .parts
            .iter()
            .map(|p| (p.name.clone(), p.mesh.triangle_count(), p.mesh.bounds()))
            .collect();
        (parts, scene.warnings.len(), scene.desc.camera.eye)
    };
    assert_eq!(summary(&checked), summary(&drawn));
    // Corners share a vertex by position (the bunny has no texture coordinates) within each
    // piece of the file read on its own: far fewer vertices than corners, where reading flat
    // makes one a corner (208,353), and a drawn mesh welds about one a position.
    let mesh = &checked.objects[0].parts[0].mesh;
    assert!(
        mesh.vertices.len() * 3 < mesh.indices.len(),
        "{} vertices for {} corners",
        mesh.vertices.len(),
        mesh.indices.len()
    );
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
            .all(|p| p.maps.diffuse == Some(0) && p.mesh.has_uvs)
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
                assert!(!problems.errors.is_empty());
                assert!(
                    problems.errors.iter().all(|p| !p.message.is_empty()),
                    "{name}: empty message"
                );
                assert!(
                    text.contains(".obj")
                        || text.contains(".mtl")
                        || text.contains(".png")
                        || text.contains(".jpg")
                        // pbr-mat-ext.mtl's `map_Ke emissive.tex`, which the folder lacks.
                        || text.contains(".tex: error: cannot read texture"),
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
    assert!(refusal("invalid_index.obj").contains("invalid_index.obj:12: error: face vertex '7': vertex index 7 is out of range (6 defined so far)"), "{}", refusal("invalid_index.obj"));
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

/// Triangles by part, as (name, material) → the positions of each triangle's corners, with
/// triangles of no area left out (phong drops the polygons they come from).
type Triangles = std::collections::BTreeMap<(String, Option<String>), Vec<[[u32; 3]; 3]>>;

fn has_area(corners: &[[f32; 3]; 3]) -> bool {
    let [a, b, c] = corners.map(glam::Vec3::from);
    (b - a).cross(c - a).length_squared() > 0.0
}

fn sorted(mut triangles: Triangles) -> Triangles {
    for list in triangles.values_mut() {
        list.sort();
    }
    triangles.retain(|_, list| !list.is_empty());
    triangles
}

/// tobj's triangles, and the names of the materials its MTL files define (a `usemtl` of any
/// other name gives tobj no material).
fn tobj_triangles(path: &Path) -> Option<(Triangles, Vec<String>)> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj(path, &options).ok()?;
    let materials = materials.ok()?;
    let mut triangles = Triangles::new();
    for model in models {
        let mesh = &model.mesh;
        let material = mesh.material_id.map(|i| materials[i].name.clone());
        let name = if model.name == "unnamed_object" {
            path.file_stem().unwrap().to_string_lossy().into_owned()
        } else {
            model.name.clone()
        };
        let entry = triangles.entry((name, material)).or_default();
        for triangle in mesh.indices.chunks_exact(3) {
            let corners = [0, 1, 2].map(|k| {
                let i = triangle[k] as usize * 3;
                [
                    mesh.positions[i],
                    mesh.positions[i + 1],
                    mesh.positions[i + 2],
                ]
            });
            if has_area(&corners) {
                entry.push(corners.map(|c| c.map(f32::to_bits)));
            }
        }
    }
    let names = materials.iter().map(|m| m.name.clone()).collect();
    Some((sorted(triangles), names))
}

fn phong_triangles(file: &obj::ObjFile, known_materials: &[String]) -> Triangles {
    let mut triangles = Triangles::new();
    for part in &file.parts {
        let material = part
            .usemtl
            .as_ref()
            .map(|m| m.0.clone())
            .filter(|m| known_materials.contains(m));
        let key = (part.name.clone(), material);
        let entry = triangles.entry(key).or_default();
        let mesh = &part.mesh;
        for triangle in mesh.indices.chunks_exact(3) {
            let corners = [0, 1, 2].map(|k| mesh.vertices[triangle[k] as usize].position);
            if has_area(&corners) {
                entry.push(corners.map(|c| c.map(f32::to_bits)));
            }
        }
    }
    sorted(triangles)
}

/// Standard files read as tobj reads them: the same parts (by name and material), the same
/// triangles, the same positions to the bit, over every fixture both readers load.
#[test]
fn standard_files_give_the_parts_and_triangles_tobj_gives() {
    // Files phong reads differently on purpose, each with the reason.
    let exceptions: &[(&str, &str)] = &[
        // `v x y z w`: tobj divides by w; the OBJ specification gives w only to rational curves
        // and surfaces, so phong reads a polygon's vertex as x y z.
        ("cube-vertex-w-component.obj", "tobj divides positions by w"),
        // `l` is a polyline; tobj reads it as a face and splits it into triangles.
        ("line-prim.obj", "tobj makes triangles of lines"),
    ];
    // Files with concave faces, which tobj fans from their first corner and phong clips: the
    // same parts and triangle counts, other triangles. A ring as one 66-corner face, fanned over
    // its hole; tinyobjloader's issue 319 (concave faces triangulated wrong), faces where one
    // fan triangle winds against its polygon.
    let concave = [
        "concave_polygon.obj",
        "issue-319-002.obj",
        "issue-319-003.obj",
    ];
    let fixtures = repo().join("tests/fixtures");
    let (mut compared, mut closing) = (Vec::new(), Vec::new());
    for path in common::files_under(&fixtures, "obj") {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if exceptions.iter().any(|(file, _)| *file == name) {
            continue;
        }
        let Ok(bytes) = std::fs::read(&path) else {
            continue;
        };
        let Ok(ours) = obj::parse_obj(&bytes, &path, Groups::Auto) else {
            continue;
        };
        let Some((theirs, known_materials)) = tobj_triangles(&path) else {
            continue;
        };
        if ours.reading != obj::Reading::Standard {
            closing.push(name);
            continue;
        }
        let mine = phong_triangles(&ours, &known_materials);
        let parts = |t: &Triangles| -> Vec<(String, Option<String>, usize)> {
            t.iter()
                .map(|((n, m), list)| (n.clone(), m.clone(), list.len()))
                .collect()
        };
        assert_eq!(
            parts(&mine),
            parts(&theirs),
            "{name}: parts and triangle counts"
        );
        assert_eq!(
            mine == theirs,
            !concave.contains(&name.as_str()),
            "{name}: triangle positions differ from tobj's, or a concave face is fanned"
        );
        compared.push(name);
    }
    eprintln!(
        "compared with tobj: {}; read the closing way: {closing:?}",
        compared.len()
    );
    assert!(
        compared.len() >= 25,
        "compared only {}: {compared:?}",
        compared.len()
    );
    // No file of the peers' suites carries the closing convention's sign.
    assert!(closing.is_empty(), "read the closing way: {closing:?}");
}

/// `blocks` blocks of four vertices and their faces, a few megabytes in all so the reader cuts
/// it into many pieces: groups and materials switch throughout (names coming back, so parts
/// merge across pieces), quads use their own vertices by negative indices and triangles reach
/// back to the file's first vertex; comments, blank lines and `\r\n` endings between.
fn many_pieces_obj(blocks: usize) -> String {
    use std::fmt::Write as _;
    let mut obj = String::from("# many pieces\nv 0 0 0\n");
    for b in 0..blocks {
        let x = b as f32 * 0.25;
        let _ = write!(
            obj,
            "v {x} 0 0\nv {} 0 0\nv {} 1 0.5\nv {x} 1 0\n",
            x + 1.0,
            x + 1.0
        );
        if b % 7 == 0 {
            let _ = writeln!(obj, "g part{}", b / 7 % 5);
        }
        if b % 11 == 0 {
            let _ = writeln!(obj, "usemtl m{}", b % 3);
        }
        let ending = if b % 5 == 0 { "\r\n" } else { "\n" };
        let first = 4 * b + 2;
        let _ = write!(
            obj,
            "f -4 -3 -2 -1{ending}f 1 {} {}\n\n# block {b}\n",
            first + 1,
            first + 2
        );
    }
    obj
}

/// A file of many pieces reads as tobj reads it: the parts, their triangles, every position to
/// the bit.
#[test]
fn a_file_read_in_many_pieces_gives_the_parts_and_triangles_tobj_gives() {
    let text = many_pieces_obj(30_000);
    assert!(text.len() > 2_500_000, "{} bytes", text.len());
    let folder = folder_with(&[("many.obj", &text)]);
    let path = folder.path().join("many.obj");
    let ours = read_obj(&path);
    let (theirs, known) = tobj_triangles(&path).expect("tobj reads it");
    let mine = phong_triangles(&ours, &known);
    assert_eq!(mine.len(), 5, "{:?}", mine.keys().collect::<Vec<_>>());
    let triangles: usize = mine.values().map(Vec::len).sum();
    assert_eq!(triangles, 30_000 * 3);
    assert!(mine == theirs, "triangle positions differ from tobj's");
}

/// Errors keep their line wherever the file is cut, and the first bad line is the one told:
/// a face before a bad vertex in the same piece, a vertex before a bad face.
#[test]
fn errors_in_a_file_of_many_pieces_name_their_line() {
    let blocks = 20_000;
    let line_of = |text: &str| text.matches('\n').count() + 1;
    let first = many_pieces_obj(blocks / 2);
    let second = many_pieces_obj(blocks / 2).replacen("# many pieces\nv 0 0 0\n", "", 1);
    let cases = [
        // At the very end.
        (
            format!("{first}{second}f 1 2 99999999\n"),
            line_of(&format!("{first}{second}")),
            "vertex index 99999999 is out of range",
        ),
        // A bad face, then a bad vertex a few lines on.
        (
            format!("{first}f 1 2 99999999\nv 0 0 0\nv 0 0 x\n{second}"),
            line_of(&first),
            "vertex index 99999999 is out of range",
        ),
        // A bad vertex, then a bad face a piece later.
        (
            format!("{first}v 0 0 x\n{second}f 1 2 99999999\n"),
            line_of(&first),
            "vertex component 'x' is not a number",
        ),
        // A face that uses a vertex defined only after it.
        (
            format!("{first}f 1 2 {}\n{second}", 4 * blocks),
            line_of(&first),
            "out of range",
        ),
    ];
    for (text, line, message) in cases {
        let error = obj::parse_obj(text.as_bytes(), Path::new("many.obj"), Groups::Auto)
            .expect_err(message);
        assert_eq!(error.line, Some(line), "{message}: {error}");
        assert!(error.message.contains(message), "{error}");
    }
    // A material line after more vertices than a piece holds still has faces before it.
    let vertices = "v 1 2 3\n".repeat(50_000);
    let text = format!("{first}{vertices}material gold\n{second}");
    let file = obj::parse_obj(text.as_bytes(), Path::new("many.obj"), Groups::Auto)
        .unwrap_or_else(|e| panic!("{e}"));
    let presets: Vec<_> = file
        .parts
        .iter()
        .filter_map(|p| p.preset.as_ref())
        .collect();
    assert_eq!(presets.len(), 1, "{presets:?}");
    assert_eq!(presets[0].line, line_of(&format!("{first}{vertices}")));
}

/// `s off` at the top of a file keeps every face flat to its end, however many pieces it is
/// read in; without it, the same faces are smoothed.
#[test]
fn a_smoothing_group_holds_across_the_pieces_of_a_file() {
    use std::fmt::Write as _;
    let mut faces = String::new();
    for b in 0..20_000 {
        let x = b as f32 * 2.0;
        // Two triangles meeting at a right angle along their shared edge.
        let _ = write!(
            faces,
            "v {x} 0 0\nv {} 0 0\nv {} 1 0\nv {} 0 1\nf -4 -3 -2\nf -4 -1 -3\n",
            x + 1.0,
            x + 1.0,
            x + 1.0
        );
    }
    let read = |text: &str| {
        let options = obj::ReadOptions {
            groups: Groups::Standard,
            normals: phong::scene::Normals::Smooth(180.0),
            unlit: false,
        };
        let bytes = text.as_bytes();
        obj::read_obj(bytes, bytes.len() as u64, Path::new("s.obj"), options, None).unwrap()
    };
    // How many corners have a normal other than their triangle's own.
    let smoothed_corners = |file: &obj::ObjFile| -> usize {
        let mesh = &file.parts[0].mesh;
        mesh.indices
            .chunks_exact(3)
            .map(|triangle| {
                let at = |k: usize| glam::Vec3::from(mesh.vertices[triangle[k] as usize].position);
                let flat = (at(1) - at(0)).cross(at(2) - at(0)).normalize();
                triangle
                    .iter()
                    .filter(|&&v| {
                        let normal = glam::Vec3::from(mesh.vertices[v as usize].normal);
                        normal.distance(flat) > 1e-6
                    })
                    .count()
            })
            .sum()
    };
    assert_eq!(smoothed_corners(&read(&format!("s off\n{faces}"))), 0);
    // Each triangle has two corners on the shared edge.
    assert_eq!(smoothed_corners(&read(&faces)), 20_000 * 4);
}

/// The loader averages each image down as the scene reads it, so no frame does: a colour map
/// in the scene's colour mode, a specular map's strengths as stored. A load that draws nothing
/// averages none.
#[test]
fn a_drawn_load_makes_each_images_mip_chain_as_its_parts_read_it_and_a_check_makes_none() {
    use phong::core::color::ColorMode;
    let obj = "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3 4/4\n";
    let mtl = "newmtl m\nKd 0.7 0.7 0.7\nKs 1 1 1\nmap_Kd wood.png\nmap_Ks stripes.png\n";
    let scene = "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), color: Srgb,
        lights: [Point(position: (0, 1, 2))], objects: [(obj: \"quad.obj\")])";
    let dir = folder_with(&[("quad.obj", obj), ("quad.mtl", mtl), ("scene.ron", scene)]);
    for name in ["wood.png", "stripes.png"] {
        image::RgbaImage::from_fn(16, 8, |x, y| {
            image::Rgba([(x * 16) as u8, (y * 32) as u8, 90, 255])
        })
        .save(dir.path().join(name))
        .unwrap();
    }
    let path = dir.path().join("scene.ron");
    let drawn = load(&path);
    let maps = &drawn.objects[0].parts[0].maps;
    let (diffuse, specular) = (
        &drawn.textures[*maps.diffuse.as_ref().unwrap()],
        &drawn.textures[*maps.specular.as_ref().unwrap()],
    );
    assert!(diffuse.has_mip_chain(ColorMode::Srgb) && !diffuse.has_mip_chain(ColorMode::Direct));
    assert!(specular.has_mip_chain(ColorMode::Direct) && !specular.has_mip_chain(ColorMode::Srgb));
    assert_eq!(
        *diffuse.mip_chain(ColorMode::Srgb),
        phong::core::mipmaps::smaller_levels(
            diffuse.width,
            diffuse.height,
            &diffuse.rgba,
            ColorMode::Srgb
        )
    );
    let mut cache = assets::AssetCache::drawing_nothing(assets::Limits::default());
    let checked = assets::load_scene_with(&path, &mut cache, &Default::default()).unwrap();
    for image in &checked.textures {
        assert!(!image.has_mip_chain(ColorMode::Srgb) && !image.has_mip_chain(ColorMode::Direct));
    }
}

#[test]
fn parts_with_equal_materials_share_one_copy_of_it() {
    // A million parts in four presets hold four materials, not a million (the peak of `phong
    // bench entities` at a million).
    let objects: String = ["gold", "ruby", "gold", "gold", "ruby"]
        .iter()
        .map(|preset| format!("(obj: \"q.obj\", material: Preset(\"{preset}\")),"))
        .collect();
    let scene = format!(
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [{objects}])"
    );
    let dir = folder_with(&[("q.obj", common::QUAD_OBJ), ("scene.ron", &scene)]);
    let loaded = load(&dir.path().join("scene.ron"));
    let material = |i: usize| &loaded.objects[i].parts[0].material;
    assert!(std::sync::Arc::ptr_eq(material(0), material(2)));
    assert!(std::sync::Arc::ptr_eq(material(0), material(3)));
    assert!(std::sync::Arc::ptr_eq(material(1), material(4)));
    assert!(!std::sync::Arc::ptr_eq(material(0), material(1)));
    assert_eq!(material(1).name, "ruby");
}
