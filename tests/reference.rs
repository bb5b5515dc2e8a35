//! The f64 reference renderer against hand-worked values, and the GPU against the reference.

mod common;

use common::{CUBE_ON_FLOOR_OBJ, QUAD_OBJ, folder_with, load};
use phong::assets::source::builtin_scene_path;
use phong::reference::{ReferenceSettings, render_reference};
use phong::render::{Gpu, RenderSettings, SceneRenderer};
use phong::report::{ErrorStats, unit_rgb};

fn reference_of(
    scene: &phong::assets::LoadedScene,
    width: u32,
    height: u32,
    n: u32,
) -> phong::reference::ReferenceImage {
    let mut renderer = common::renderer(scene, width, height, 1);
    renderer.render().unwrap();
    reference_from(&mut renderer, width, height, n)
}

/// The reference image, at `n`x`n` samples a pixel, of the World `renderer` drew last.
fn reference_from(
    renderer: &mut SceneRenderer,
    width: u32,
    height: u32,
    n: u32,
) -> phong::reference::ReferenceImage {
    render_reference(
        &mut renderer.world,
        ReferenceSettings {
            width,
            height,
            samples_per_axis: n,
        },
    )
}

/// The GPU's image of `scene` at 4x MSAA, as 0..=1 floats, filtering textures isotropically as
/// the reference does.
fn gpu_image(scene: &phong::assets::LoadedScene, width: u32, height: u32) -> Vec<[f64; 3]> {
    let settings = RenderSettings {
        anisotropic: false,
        ..RenderSettings::sized(width, height, 4)
    };
    let mut gpu = SceneRenderer::new(Gpu::headless().unwrap(), scene, settings).unwrap();
    unit_rgb(&gpu.render().unwrap())
}

/// How far the GPU's image of `scene` is from the reference's at `n`x`n` samples a pixel, off
/// the edges.
fn gpu_against_reference(
    scene: &phong::assets::LoadedScene,
    width: u32,
    height: u32,
    n: u32,
) -> ErrorStats {
    off_edges(
        &gpu_image(scene, width, height),
        &reference_of(scene, width, height, n),
    )
}

/// How far `image` is from the reference's, over the pixels that hold no edge.
fn off_edges(image: &[[f64; 3]], truth: &phong::reference::ReferenceImage) -> ErrorStats {
    ErrorStats::between(image, truth, |i| !truth.edges[i])
}

#[test]
fn reference_matches_the_hand_worked_phong_sum() {
    let scene = "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0), fov_y: 60), background: (0, 0, 0),
        lights: [Point(position: (0, 0, 1), ambient: (0.5, 0.5, 0.5), diffuse: (0.6, 0.6, 0.6), specular: (0.5, 0.5, 0.5), marker: false)],
        objects: [(obj: \"quad.obj\", material: Inline(ambient: (0.2, 0.4, 0.6), diffuse: (0.5, 0.3, 0.2), specular: (0.3, 0.2, 0.1), shininess: 16))])";
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", scene)]);
    let image = reference_of(&load(&dir.path().join("scene.ron")), 101, 101, 1);
    let expected = [
        0.5 * 0.2 + 0.6 * 0.5 + 0.5 * 0.3,
        0.5 * 0.4 + 0.6 * 0.3 + 0.5 * 0.2,
        0.5 * 0.6 + 0.6 * 0.2 + 0.5 * 0.1,
    ];
    let centre = image.pixel(50, 50);
    // The scene's numbers are f32 (0.2f32 is 0.2 + 3e-9): that, not the f64 arithmetic, sets
    // the tolerance.
    for c in 0..3 {
        assert!(
            (centre[c] - expected[c]).abs() < 1e-6,
            "{centre:?} vs {expected:?}"
        );
    }
    // Off the quad: background, and no silhouette in the middle of it.
    assert_eq!(image.pixel(0, 0), [0.0; 3]);
    assert!(!image.edges[(50 * 101 + 50) as usize]);
}

#[test]
fn gpu_at_msaa_4_is_within_40_db_of_the_reference_and_50_db_off_the_edges() {
    let scene = load(&builtin_scene_path());
    let (w, h) = (200, 150);
    let truth = reference_of(&scene, w, h, 8);
    let image = gpu_image(&scene, w, h);
    let whole = ErrorStats::between(&image, &truth, |_| true);
    let masked = off_edges(&image, &truth);
    eprintln!("whole {whole:?}\nmasked {masked:?}");
    assert!(whole.psnr_db >= 40.0, "{whole:?}");
    assert!(masked.psnr_db >= 50.0, "{masked:?}");
}

#[test]
fn spot_lights_and_blinn_phong_on_the_gpu_agree_with_the_reference() {
    let scene = "Scene(camera: (eye: (0, 1, 3.4), target: (0, 1, 0)), shading: BlinnPhong,
        lights: [Spot(position: (0, 1.9, 0.3), direction: (0.1, -1, -0.2), inner_degrees: 18, outer_degrees: 35,
                      ambient: (0.05, 0.05, 0.05), diffuse: (0.9, 0.9, 0.9), attenuation: (1, 0.2, 0.1))],
        objects: [(obj: \"box.obj\", groups: Closing, material: Preset(\"pearl\"), parts: {\"tallBox\": Preset(\"gold\")})])";
    let dir = folder_with(&[("scene.ron", scene)]);
    std::fs::copy(
        common::repo().join("assets/cornell_box/CornellBox-Original.obj"),
        dir.path().join("box.obj"),
    )
    .unwrap();
    std::fs::copy(
        common::repo().join("assets/cornell_box/CornellBox-Original.mtl"),
        dir.path().join("CornellBox-Original.mtl"),
    )
    .unwrap();
    let scene = load(&dir.path().join("scene.ron"));
    let (w, h) = (200, 150);
    let masked = gpu_against_reference(&scene, w, h, 8);
    assert!(masked.psnr_db >= 50.0, "{masked:?}");
}

#[test]
fn textured_crates_on_the_gpu_agree_with_the_trilinear_reference() {
    let scene = load(&common::repo().join("scenes/textured_crates.ron"));
    let (w, h) = (200, 150);
    let masked = gpu_against_reference(&scene, w, h, 4);
    assert!(masked.psnr_db >= 50.0, "{masked:?}");
}

#[test]
fn diffuse_specular_and_emission_maps_on_the_gpu_agree_with_the_reference() {
    let obj = "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3 4/4\n";
    let mtl = "newmtl m\nKa 0.2 0.2 0.2\nKd 0.7 0.7 0.7\nKs 1 1 1\nNs 20\nKe 0.3 0.3 0.3\nmap_Kd wood.png\nmap_Ks stripes.png\nmap_Ke dots.png\n";
    let scene = "Scene(camera: (eye: (0.6, 0.8, 1.6), target: (0, 0, 0)), color: Srgb,
        lights: [Point(position: (0.3, 0.5, 1.2), ambient: (0.3, 0.3, 0.3), diffuse: (0.9, 0.9, 0.9), specular: (1, 1, 1))],
        objects: [(obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -50)))])";
    let dir = folder_with(&[("quad.obj", obj), ("quad.mtl", mtl), ("scene.ron", scene)]);
    let pattern = |name: &str, f: fn(u32, u32) -> [u8; 3]| {
        image::RgbaImage::from_fn(64, 64, |x, y| {
            let [r, g, b] = f(x, y);
            image::Rgba([r, g, b, 255])
        })
        .save(dir.path().join(name))
        .unwrap();
    };
    pattern("wood.png", |x, y| [(x * 4) as u8, 120, (y * 4) as u8]);
    pattern(
        "stripes.png",
        |x, _| if x % 8 < 4 { [255; 3] } else { [40; 3] },
    );
    pattern("dots.png", |x, y| {
        if (x / 8 + y / 8) % 2 == 0 {
            [255, 200, 0]
        } else {
            [0; 3]
        }
    });
    let scene = load(&dir.path().join("scene.ron"));
    let (w, h) = (160, 120);
    let masked = gpu_against_reference(&scene, w, h, 4);
    assert!(masked.psnr_db >= 50.0, "{masked:?}");
}

#[test]
fn assimps_vertex_coloured_cube_agrees_with_the_reference_in_both_colour_modes() {
    // The cube of `v x y z r g b` lines, seen across a corner, on an uncoloured quad drawn by
    // the plain pipeline beside it. In Srgb the colours are read as sRGB, as material colours.
    let cube = common::repo().join("tests/fixtures/assimp/cube_with_vertexcolors.obj");
    for color in ["Direct", "Srgb"] {
        let scene = format!(
            "Scene(camera: (eye: (2.4, 1.9, 2.8), target: (0.5, 0.5, 0.5)), color: {color},
                lights: [Point(position: (2, 3, 2), ambient: (0.3, 0.3, 0.3), diffuse: (0.8, 0.8, 0.8), specular: (0.5, 0.5, 0.5))],
                objects: [
                    (obj: {cube:?}, material: Inline(ambient: (1, 1, 1), diffuse: (1, 1, 1), specular: (0.3, 0.3, 0.3), shininess: 20)),
                    (obj: \"quad.obj\", transform: (translate: (0.5, -0.01, 0.5), rotate: (axis: (1, 0, 0), degrees: -90), scale: 2)),
                ])"
        );
        let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", &scene)]);
        let loaded = load(&dir.path().join("scene.ron"));
        assert!(!loaded.objects[0].parts[0].mesh.colors.is_empty());
        let masked = gpu_against_reference(&loaded, 160, 120, 4);
        assert!(masked.psnr_db >= 50.0, "{color}: {masked:?}");
    }
}

/// The pixels where `shadowed` is darker than `lit` by more than 10 levels in every channel.
fn darker_pixels(
    lit: &phong::reference::ReferenceImage,
    shadowed: &phong::reference::ReferenceImage,
) -> usize {
    lit.pixels
        .iter()
        .zip(&shadowed.pixels)
        .filter(|(lit, shadowed)| (0..3).all(|c| lit[c] - shadowed[c] > 10.0 / 255.0))
        .count()
}

#[test]
fn the_shadowed_cornell_box_on_the_gpu_agrees_with_shadow_rays() {
    let scene = load(&common::repo().join("scenes/shadowed_cornell_box.ron"));
    let (w, h) = (200, 150);
    let truth = reference_of(&scene, w, h, 4);
    let image = gpu_image(&scene, w, h);
    let masked = off_edges(&image, &truth);
    // Shadow edges are where the two differ: the GPU's are 3x3 texels of a 1024² map soft, the
    // reference's exact.
    assert!(masked.psnr_db >= 45.0, "{masked:?}");
    // And the shadows are there to agree on: without them, the reference differs a good deal.
    let unshadowed = reference_of(
        &load(&common::repo().join("scenes/cornell_box.ron")),
        w,
        h,
        4,
    );
    let darker = darker_pixels(&unshadowed, &truth);
    // The boxes' shadows on the floor and walls: about 3 % of the frame.
    assert!(
        darker * 50 > (w * h) as usize,
        "only {darker} pixels are darker in shadow"
    );
}

#[test]
fn instances_of_one_mesh_each_take_their_own_transform_and_material() {
    // 24 spinning cubes and octahedra in four presets: the GPU draws each mesh's entities as
    // instances of one draw, the reference entity by entity.
    let dir = tempfile::tempdir().unwrap();
    let path = phong::bench::write_many_cubes(dir.path(), 24, true).unwrap();
    let scene = load(&path);
    let (w, h) = (200, 150);
    let settings = RenderSettings::sized(w, h, 4);
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
    renderer.set_time(0.7);
    let image = unit_rgb(&renderer.render().unwrap());
    let batches = renderer
        .world
        .resource::<phong::render::PhongRenderer>()
        .batch_count();
    assert_eq!(batches, 2, "one instanced draw per mesh");
    let truth = reference_from(&mut renderer, w, h, 4);
    let masked = off_edges(&image, &truth);
    assert!(masked.psnr_db >= 50.0, "{masked:?}");
    // Four presets lit differently, and the background: the instances are not all one colour.
    let mut colours: Vec<[u8; 3]> = image.iter().map(|p| p.map(|c| (c * 8.0) as u8)).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() >= 5, "{colours:?}");
}

#[test]
fn culled_instances_leave_nothing_in_view_undrawn() {
    // Inside a corner of the 400-object grid, looking along its edge: most objects are behind
    // or beside the view and the main pass leaves them out; the reference draws every one, so
    // an object culled while a corner of it was in view would show as a hole.
    let dir = tempfile::tempdir().unwrap();
    let path = phong::bench::write_many_cubes(dir.path(), 400, false).unwrap();
    let mut scene = load(&path);
    scene.desc.camera.eye = [0.0, 2.0, -21.0];
    scene.desc.camera.target = [-10.0, 0.0, -19.0];
    let (w, h) = (200, 150);
    let mut renderer = common::renderer(&scene, w, h, 4);
    let image = unit_rgb(&renderer.render().unwrap());
    let drawn = renderer
        .world
        .resource::<phong::render::PhongRenderer>()
        .drawn_instances();
    assert!((1..200).contains(&drawn), "{drawn} of 400 drawn");
    let truth = reference_from(&mut renderer, w, h, 4);
    let masked = off_edges(&image, &truth);
    assert!(masked.psnr_db >= 50.0, "{drawn} drawn: {masked:?}");
    let background = image.iter().filter(|p| p[0] < 0.06 && p[1] < 0.06).count();
    assert!(
        background < image.len() * 9 / 10,
        "the view holds objects: {background} of {} pixels background",
        image.len()
    );
}

#[test]
fn a_solid_mesh_shows_only_its_front_faces_from_outside_and_both_from_within_or_mirrored() {
    // A closed cube wound outward is drawn with its back faces left out wherever that cannot
    // show: the reference draws every face, so a view into its inside (from within, through
    // the near plane cutting it open, or through a mirroring matrix) drawn one-sided would
    // show background or the wrong walls.
    let files = [("cube.obj", CUBE_ON_FLOOR_OBJ)];
    let scene = |eye: &str, target: &str, near: f64, transform: &str| {
        format!(
            "Scene(camera: (eye: {eye}, target: {target}, near: {near}),
                lights: [Directional(direction: (-0.4, -1, -0.7), ambient: (0.2, 0.2, 0.2))],
                objects: [(obj: \"cube.obj\", material: Preset(\"ruby\"), transform: ({transform}))])"
        )
    };
    let cases = [
        (
            "from outside",
            scene("(1.5, 2, 3)", "(0, 0.5, 0)", 0.1, ""),
            1,
        ),
        (
            "from within",
            scene("(0, 0.5, 0)", "(0.3, 0.4, -1)", 0.05, ""),
            0,
        ),
        // The eye lies beyond the cube's bounding sphere, the near plane inside the cube.
        (
            "cut open by the near plane",
            scene("(0, 0.5, 1.5)", "(0, 0.5, 0)", 1.2, ""),
            0,
        ),
        (
            "mirrored",
            scene("(1.5, 2, 3)", "(0, 0.5, 0)", 0.1, "scale: (-1, 1, 1)"),
            0,
        ),
    ];
    let (w, h) = (160, 120);
    for (case, text, front_only) in cases {
        let dir = folder_with(&[files[0], ("scene.ron", &text)]);
        let scene = load(&dir.path().join("scene.ron"));
        let mut renderer = common::renderer(&scene, w, h, 4);
        let image = unit_rgb(&renderer.render().unwrap());
        let drawn = renderer.world.resource::<phong::render::PhongRenderer>();
        assert_eq!(drawn.drawn_instances(), 1, "{case}");
        assert_eq!(drawn.front_only_instances(), front_only, "{case}");
        let truth = reference_from(&mut renderer, w, h, 4);
        let masked = off_edges(&image, &truth);
        assert!(masked.psnr_db >= 50.0, "{case}: {masked:?}");
    }
}

/// The pixels the shadows of `scene` darken in the reference: its image against the same scene
/// with `shadows: false`.
fn shadowed_pixels(with: &str, without: &str, files: &[(&str, &str)]) -> (f64, usize) {
    let (w, h) = (160, 120);
    let scene_of = |text: &str| {
        let dir = folder_with(&[files, &[("scene.ron", text)]].concat());
        load(&dir.path().join("scene.ron"))
    };
    let scene = scene_of(with);
    let truth = reference_of(&scene, w, h, 4);
    let masked = off_edges(&gpu_image(&scene, w, h), &truth);
    let lit = reference_of(&scene_of(without), w, h, 4);
    let darker = darker_pixels(&lit, &truth);
    (masked.psnr_db, darker)
}

#[test]
fn a_narrow_spot_and_a_point_light_beside_its_caster_shadow_as_shadow_rays_do() {
    let floor =
        "(obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -90), scale: 4))";
    let files = [("quad.obj", QUAD_OBJ), ("cube.obj", CUBE_ON_FLOOR_OBJ)];
    // A spot of 25°, narrower than the 60° past which a spot gets a cube, slanting down onto a
    // cube from the side, its direction three units long.
    let spot = |shadows: bool| {
        format!(
            "Scene(camera: (eye: (0, 4, 5), target: (-0.5, 0, 0)),
                lights: [Spot(position: (2, 2.5, 0), direction: (-2, -2.5, 0), inner_degrees: 20, outer_degrees: 25, ambient: (0.1, 0.1, 0.1), shadows: {shadows})],
                objects: [{floor}, (obj: \"cube.obj\", transform: (scale: 0.8))])"
        )
    };
    let (psnr, darker) = shadowed_pixels(&spot(true), &spot(false), &files);
    assert!(psnr >= 45.0, "spot: {psnr:.1} dB");
    assert!(darker > 300, "spot: only {darker} pixels in shadow");
    // A point light with its caster on its +x side and a wall behind that to take the shadow:
    // the cube map's +x face alone sees the cube.
    let point = |shadows: bool| {
        format!(
            "Scene(camera: (eye: (0, 3, 6), target: (1.2, 0.5, 0)),
                lights: [Point(position: (0, 0.8, 0), ambient: (0.1, 0.1, 0.1), shadows: {shadows})],
                objects: [{floor},
                    (obj: \"quad.obj\", transform: (translate: (3, 1, 0), rotate: (axis: (0, 1, 0), degrees: -90), scale: 2)),
                    (obj: \"cube.obj\", transform: (translate: (1.4, 0, 0), scale: 0.6))])"
        )
    };
    let (psnr, darker) = shadowed_pixels(&point(true), &point(false), &files);
    assert!(psnr >= 45.0, "point: {psnr:.1} dB");
    assert!(darker > 300, "point: only {darker} pixels in shadow");
}

#[test]
fn blended_and_cut_out_parts_on_the_gpu_agree_with_the_reference_from_either_side() {
    // Three overlapping quads blended by `d`, `Tr` and `d`, a transparent box, and two quads
    // cut out by `map_d` (a grey mask, and a texture's alpha), over an opaque floor.
    let obj = common::repo().join("assets/translucent/translucent.obj");
    let dir = tempfile::tempdir().unwrap();
    // From the front, from behind (the blended order reversed), and beside the box, whose far
    // side must be drawn before its near one: views where no two parts interleave in depth, so
    // the order by part is the order at every pixel (from (3, 0.6, 1.5) the box's far side lies
    // behind the green quad and its near side in front: 40 dB).
    // Last, the same seen in a mirror (x scaled by -1), which turns every part's winding round
    // on screen, so the box's far side is the one its front faces show.
    let views = [
        ("(0.8, 0.9, 4)", "(0, 0, 0)", 1),
        ("(-1.2, 1.1, -4)", "(0, 0, 0)", 1),
        ("(4.2, 0.5, 0.4)", "(1.8, -0.6, -0.2)", 1),
        ("(-4.2, 0.5, 0.4)", "(-1.8, -0.6, -0.2)", -1),
    ];
    for color in ["Direct", "Srgb"] {
        for (eye, target, x_scale) in views {
            let scene = format!(
                "Scene(camera: (eye: {eye}, target: {target}), color: {color},
                    lights: [Point(position: (1, 2, 3), ambient: (0.4, 0.4, 0.4), diffuse: (0.8, 0.8, 0.8), specular: (1, 1, 1))],
                    objects: [(obj: {obj:?}, transform: (scale: ({x_scale}, 1, 1)))])"
            );
            std::fs::write(dir.path().join("scene.ron"), scene).unwrap();
            let loaded = load(&dir.path().join("scene.ron"));
            assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
            let masked = gpu_against_reference(&loaded, 200, 150, 4);
            eprintln!("{color} from {eye}: {masked:?}");
            assert!(masked.psnr_db >= 45.0, "{color} from {eye}: {masked:?}");
        }
    }
}

/// `scenes/normal_maps.ron` seen from `eye`, in `color` mode, mirrored in x where `x_scale` is
/// -1; without its maps where `maps` is false.
fn normal_mapped_scene(eye: &str, color: &str, x_scale: i32, maps: bool) -> String {
    let folder = common::repo().join("assets");
    let plaques = folder.join("normal_maps/plaques.obj");
    let sphere = folder.join("sphere/sphere-cylcoords-1k.obj");
    let bumps = folder.join("normal_maps/bumps.png");
    let plaques_material = if maps {
        String::new()
    } else {
        ", material: Preset(\"bronze\")".to_string()
    };
    let normal_texture = if maps {
        format!("normal_texture: {bumps:?}")
    } else {
        String::new()
    };
    format!(
        "Scene(camera: (eye: {eye}, target: (0, 0.8, 0)), color: {color},
            lights: [Point(position: (-2, 2.5, 3), ambient: (0.3, 0.3, 0.3), diffuse: (0.9, 0.9, 0.9), specular: (1, 1, 1))],
            objects: [
                (obj: {plaques:?}, transform: (scale: ({x_scale}, 1, 1)){plaques_material}),
                (obj: {sphere:?}, transform: (translate: (0, 2, 0), scale: ({}, 0.006, 0.006)),
                    material: Inline(ambient: (0.2, 0.2, 0.2), diffuse: (0.7, 0.7, 0.7), specular: (0.8, 0.8, 0.8), shininess: 60, {normal_texture})),
            ])",
        0.006 * f64::from(x_scale)
    )
}

#[test]
fn normal_and_bump_maps_on_the_gpu_agree_with_the_reference() {
    // A quad with a tangent-space map of bumps (`norm`), one with a height map of grooves
    // (`bump -bm 4`) made a normal map at load, and a sphere with the bumps as an inline
    // normal_texture: from the front, at a slant, and in a mirror (which turns the bitangent).
    let dir = tempfile::tempdir().unwrap();
    let scene_at = |text: String| {
        std::fs::write(dir.path().join("scene.ron"), text).unwrap();
        load(&dir.path().join("scene.ron"))
    };
    for color in ["Direct", "Srgb"] {
        for (eye, x_scale) in [
            ("(0, 0.9, 6)", 1),
            ("(3.5, 2.5, 4)", 1),
            ("(-2, 0.4, 5)", -1),
        ] {
            let loaded = scene_at(normal_mapped_scene(eye, color, x_scale, true));
            assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
            let parts = loaded.objects.iter().flat_map(|o| &o.parts);
            for part in parts {
                assert!(part.maps.normal.is_some(), "{}", part.name);
                assert_eq!(part.mesh.tangents.len(), part.mesh.vertices.len());
            }
            // Shading that changes within a pixel (a highlight on a bump is a pixel or two
            // wide) is where multisampling and supersampling part: the GPU shades a pixel once,
            // at its centre, so the reference shades there too (1 sample), and takes the edges
            // from 4x4 samples.
            let centres = reference_of(&loaded, 200, 150, 1);
            let edges = reference_of(&loaded, 200, 150, 4).edges;
            let masked =
                ErrorStats::between(&gpu_image(&loaded, 200, 150), &centres, |i| !edges[i]);
            eprintln!("{color} from {eye}: {masked:?}");
            assert!(masked.psnr_db >= 45.0, "{color} from {eye}: {masked:?}");
        }
    }
    // The maps are seen: without them the reference's own image is far from its image with them.
    let with = scene_at(normal_mapped_scene("(0, 0.9, 6)", "Direct", 1, true));
    let with = reference_of(&with, 200, 150, 2);
    let without = scene_at(normal_mapped_scene("(0, 0.9, 6)", "Direct", 1, false));
    let without = reference_of(&without, 200, 150, 2);
    let apart = ErrorStats::between(&without.pixels, &with, |_| true);
    assert!(apart.psnr_db < 30.0, "{apart:?}");
}

#[test]
fn a_tilted_normal_map_lights_a_quad_as_its_tilted_normal_would() {
    // A quad facing the eye, `vt` u along x and v along y, lit by a directional light from the
    // side: a map whose every texel tilts the normal toward +u (or +v) must light it as that
    // normal would, Kd · max(N·L, 0), also stretched and mirrored in x (which sends u along -x,
    // and leaves v), and 1e-18 and 1e18 times the size.
    let obj = "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl m\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";
    let mtl = "newmtl m\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nnorm tilt.png\n";
    let dir = folder_with(&[("quad.obj", obj), ("quad.mtl", mtl)]);
    let tilt = std::f64::consts::FRAC_PI_6;
    for (tilted_along, light_from) in [("u", [1.0, 0.0, 1.0]), ("v", [0.0, 1.0, 1.0])] {
        let written = match tilted_along {
            "u" => [tilt.sin(), 0.0, tilt.cos()],
            _ => [0.0, tilt.sin(), tilt.cos()],
        };
        let texel = written.map(|c| ((c * 0.5 + 0.5) * 255.0).round() as u8);
        image::RgbaImage::from_pixel(8, 8, image::Rgba([texel[0], texel[1], texel[2], 255]))
            .save(dir.path().join("tilt.png"))
            .unwrap();
        let stored = glam::DVec3::from(texel.map(|c| f64::from(c) / 255.0 * 2.0 - 1.0));
        // Stretched along x, and at scales where the tangent's product with the model's 3x3
        // is too short to normalise in f32 unless the 3x3 is rescaled first (at 1e-18 the
        // tangent fell back to zero: 180 levels against 246).
        let stretches = [1.0, -1.0]
            .into_iter()
            .flat_map(|x| [(x, 1e-18), (x, 1.0), (x, 1e18)]);
        for (x_scale, size) in stretches {
            let [lx, ly, lz] = light_from;
            let scene = format!(
                "Scene(camera: (eye: (0, 0, {}), target: (0, 0, 0), near: {}, far: {}), background: (0, 0, 0),
                    lights: [Directional(direction: ({}, {}, {}), ambient: (0, 0, 0), diffuse: (1, 1, 1), specular: (0, 0, 0))],
                    objects: [(obj: \"quad.obj\", transform: (scale: ({}, {size}, {size})))])",
                3.0 * size,
                0.01 * size,
                100.0 * size,
                -lx,
                -ly,
                -lz,
                3.0 * x_scale * size,
            );
            std::fs::write(dir.path().join("scene.ron"), scene).unwrap();
            let image = common::render(&load(&dir.path().join("scene.ron")), 64, 64, 1);
            // In the world, u runs along x times the scale, v along y.
            let normal = glam::DVec3::new(stored.x * x_scale, stored.y, stored.z).normalize();
            let l = glam::DVec3::from(light_from).normalize();
            let expected = normal.dot(l).max(0.0) * 255.0;
            let centre = f64::from(image.get_pixel(32, 32)[0]);
            assert!(
                (centre - expected).abs() <= 1.0,
                "tilted along {tilted_along}, x scaled by {x_scale}, size {size}: {centre} against {expected:.1}"
            );
        }
    }
}
