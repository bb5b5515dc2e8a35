//! Viewing a scene or a bare model as F3D and MeshLab users expect: the headlight against the
//! formula wherever the camera goes, the up axis and the framing of a bare model, the background
//! flag, the grid and edges drawn only when asked, and moving frames drawn small.

mod common;

use common::{QUAD_OBJ, assert_close, folder_with, load, phong, pixel, pixel_at, stderr};
use glam::DVec3;
use phong::assets::model::UpAxis;
use phong::assets::{AssetCache, Overrides};
use phong::ecs::components::{Camera, ViewAids};
use phong::render::{Gpu, PhongRenderer, RenderSettings, SceneRenderer};
use phong::scene::LightDesc;

const ONE_LEVEL: f64 = 1.0 / 255.0;
const KD: [f64; 3] = [0.5, 0.3, 0.2];

/// The unit quad facing +z, diffuse `KD` only, seen from `eye`, lit by `lights`.
fn quad_scene(eye: [f64; 3], lights: &str) -> String {
    format!(
        "Scene(camera: (eye: ({}, {}, {}), target: (0, 0, 0), fov_y: 60), background: (0, 0, 0),
            lights: [{lights}],
            objects: [(obj: \"quad.obj\", material: Inline(ambient: (0, 0, 0), diffuse: ({}, {}, {}), specular: (0, 0, 0), shininess: 1))])",
        eye[0], eye[1], eye[2], KD[0], KD[1], KD[2]
    )
}

fn renderer_for(scene: &str, size: u32) -> (tempfile::TempDir, SceneRenderer) {
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", scene)]);
    let loaded = load(&dir.path().join("scene.ron"));
    let renderer = SceneRenderer::new(
        Gpu::headless().expect("an adapter"),
        &loaded,
        RenderSettings::sized(size, size, 1),
    )
    .unwrap();
    (dir, renderer)
}

fn move_eye(renderer: &mut SceneRenderer, eye: DVec3) {
    let mut cameras = renderer.world.query::<&mut Camera>();
    for mut camera in cameras.iter_mut(&mut renderer.world) {
        camera.eye = eye;
    }
}

#[test]
fn a_headlight_lights_what_the_camera_faces_wherever_the_camera_goes() {
    let (_dir, mut renderer) = renderer_for(
        &quad_scene([0.0, 0.0, 2.0], "Headlight(diffuse: (0.8, 0.8, 0.8))"),
        64,
    );
    // Straight on: N·L = 1 at every pixel, the light travelling the way the camera looks.
    let centre = pixel(&renderer.render().unwrap(), 32, 32);
    assert_close(centre, KD.map(|k| 0.8 * k), ONE_LEVEL, "straight on");
    // From 60° off the normal the light comes from there too: N·L = cos 60°.
    let off = 60f64.to_radians();
    move_eye(
        &mut renderer,
        DVec3::new(2.0 * off.sin(), 0.0, 2.0 * off.cos()),
    );
    let centre = pixel(&renderer.render().unwrap(), 32, 32);
    assert_close(
        centre,
        KD.map(|k| 0.8 * k * off.cos()),
        ONE_LEVEL,
        "60° off",
    );
    // L turns it off (no ambient: black) and on again.
    assert!(!phong::ecs::toggle_headlight(&mut renderer.world));
    assert_close(
        pixel(&renderer.render().unwrap(), 32, 32),
        [0.0; 3],
        ONE_LEVEL,
        "off",
    );
    assert!(phong::ecs::toggle_headlight(&mut renderer.world));
    assert_close(
        pixel(&renderer.render().unwrap(), 32, 32),
        KD.map(|k| 0.8 * k * off.cos()),
        ONE_LEVEL,
        "on again",
    );
}

#[test]
fn a_scene_without_a_headlight_keeps_its_lights_until_l_adds_one() {
    // A point light behind the quad: the side the camera sees is unlit.
    let (_dir, mut renderer) = renderer_for(
        &quad_scene(
            [0.0, 0.0, 2.0],
            "Point(position: (0, 0, -2), ambient: (0, 0, 0), marker: false)",
        ),
        64,
    );
    assert_close(
        pixel(&renderer.render().unwrap(), 32, 32),
        [0.0; 3],
        ONE_LEVEL,
        "the scene's own lights",
    );
    assert!(phong::ecs::toggle_headlight(&mut renderer.world));
    // The default headlight: diffuse 0.3.
    assert_close(
        pixel(&renderer.render().unwrap(), 32, 32),
        KD.map(|k| 0.3 * k),
        ONE_LEVEL,
        "with the default headlight",
    );
}

fn bunny() -> std::path::PathBuf {
    common::repo().join("assets/bunny/stanford-bunny.obj")
}

fn load_bunny(up: UpAxis) -> phong::assets::LoadedScene {
    let overrides = Overrides {
        up,
        ..Overrides::default()
    };
    phong::assets::load_scene_with(&bunny(), &mut AssetCache::default(), &overrides).unwrap()
}

#[test]
fn a_bare_model_stands_on_the_axis_asked_with_a_headlight_beside_key_and_fill() {
    let upright = load_bunny(UpAxis::PlusY);
    let z_up = load_bunny(UpAxis::PlusZ);
    assert_eq!(upright.desc.camera.up, [0.0, 1.0, 0.0]);
    assert_eq!(z_up.desc.camera.up, [0.0, 0.0, 1.0]);
    for scene in [&upright, &z_up] {
        let camera = &scene.desc.camera;
        let from = DVec3::from(camera.eye) - DVec3::from(camera.target);
        assert!(
            from.dot(DVec3::from(camera.up)) > 0.0,
            "seen from above its up"
        );
        let kinds: Vec<&str> = scene
            .desc
            .lights
            .iter()
            .map(|l| match l {
                LightDesc::Directional(_) => "directional",
                LightDesc::Headlight(_) => "headlight",
                _ => "other",
            })
            .collect();
        assert_eq!(kinds, ["directional", "directional", "headlight"]);
    }
    // The key light turns with the up axis: from above in both.
    let key = |scene: &phong::assets::LoadedScene| match &scene.desc.lights[0] {
        LightDesc::Directional(d) => DVec3::from(d.direction),
        _ => unreachable!(),
    };
    assert!(key(&upright).dot(DVec3::Y) < -0.5);
    assert!(key(&z_up).dot(DVec3::Z) < -0.5);
    assert!((key(&upright).length() - key(&z_up).length()).abs() < 1e-12);
}

#[test]
fn a_bare_model_fills_the_view_without_touching_its_edges() {
    let image = common::render(&load_bunny(UpAxis::PlusY), 160, 120, 1);
    let background = image.get_pixel(0, 0).0;
    let (mut lo, mut hi) = ((u32::MAX, u32::MAX), (0, 0));
    for (x, y, p) in image.enumerate_pixels() {
        if (0..3).any(|c| p.0[c].abs_diff(background[c]) > 3) {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
    }
    let (width, height) = (hi.0 - lo.0 + 1, hi.1 - lo.1 + 1);
    // Fitted to a square of the height: the taller side spans about 90 % of it.
    let spans = f64::from(width.max(height)) / 120.0;
    assert!(
        (0.8..=0.95).contains(&spans),
        "the bunny spans {width}x{height} of 160x120"
    );
    assert!(
        lo.0 > 0 && lo.1 > 0 && hi.0 < 159 && hi.1 < 119,
        "cut off at the frame: {lo:?}..{hi:?}"
    );
}

#[test]
fn the_background_and_up_flags_and_their_refusals() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        ("scene.ron", &quad_scene([0.0, 0.0, 2.0], "")),
    ]);
    let out = phong(
        dir.path(),
        &[
            "render",
            "scene.ron",
            "--background",
            "1,0,0.5",
            "--width",
            "32",
            "--height",
            "32",
            "-o",
            "red.png",
        ],
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let image = image::open(dir.path().join("red.png"))
        .unwrap()
        .into_rgba8();
    assert_eq!(image.get_pixel(0, 0).0, [255, 0, 128, 255]);
    for (args, said) in [
        (
            &["render", "scene.ron", "--background", "1,0"][..],
            "\"1,0\" is not three numbers R,G,B",
        ),
        (
            &["render", "scene.ron", "--background", "1,-1,0"],
            "each of R,G,B must be a finite number, 0 or more",
        ),
        (
            &["render", "scene.ron", "--up", "+z"],
            "--up stands a bare model (.obj) up; scene.ron is a scene",
        ),
        (
            &["render", "quad.obj", "--up", "sideways"],
            "\"sideways\" is not an axis: +x, -x, +y, -y, +z or -z",
        ),
    ] {
        let out = phong(dir.path(), args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(stderr(&out).contains(said), "{args:?}: {}", stderr(&out));
    }
}

/// The quad lying in y = 0, seen from above at a slant, under a white directional light.
fn floor_scene() -> String {
    "Scene(camera: (eye: (0, 2, 2.5), target: (0, 0, 0), fov_y: 50), background: (0, 0, 0),
        lights: [Directional(direction: (0, -1, 0), ambient: (0, 0, 0), diffuse: (1, 1, 1), specular: (0, 0, 0))],
        objects: [(obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -90)),
                   material: Inline(ambient: (0, 0, 0), diffuse: (0.5, 0.5, 0.5), specular: (0, 0, 0), shininess: 1))])"
        .to_string()
}

fn with_aids(renderer: &mut SceneRenderer, aids: ViewAids) -> image::RgbaImage {
    renderer.world.insert_resource(aids);
    renderer.render().unwrap()
}

#[test]
fn the_grid_and_the_edges_are_drawn_only_when_asked() {
    let (_dir, mut renderer) = renderer_for(&floor_scene(), 96);
    let plain = renderer.render().unwrap();
    renderer.render().unwrap();
    assert_eq!(
        renderer
            .world
            .resource::<PhongRenderer>()
            .aid_pipeline_count(),
        0,
        "nothing built for what is not asked"
    );
    let lit = pixel_at(&plain, 0.5, 0.5);
    assert_close(lit, [0.5; 3], ONE_LEVEL, "the floor");

    let grid = with_aids(
        &mut renderer,
        ViewAids {
            grid: true,
            edges: false,
        },
    );
    assert_eq!(
        renderer
            .world
            .resource::<PhongRenderer>()
            .aid_pipeline_count(),
        1
    );
    // Grid lines on the floor's plane and beyond it, where the plain frame is background.
    let grey = |p: &image::Rgba<u8>| (30..=80).contains(&p.0[0]) && p.0[0] == p.0[1];
    let beyond = grid
        .enumerate_pixels()
        .filter(|(x, y, p)| plain.get_pixel(*x, *y).0[0] == 0 && grey(p))
        .count();
    assert!(beyond > 100, "{beyond} grid pixels beside the floor");
    // The x direction in red, from the grid's centre under the floor's middle.
    assert!(
        grid.pixels().any(|p| p.0[0] > 150 && p.0[1] < 80),
        "no red x axis"
    );

    let edges = with_aids(
        &mut renderer,
        ViewAids {
            grid: false,
            edges: true,
        },
    );
    if !renderer
        .gpu
        .device
        .features()
        .contains(wgpu::Features::POLYGON_MODE_LINE)
    {
        // Said once, and the scene drawn as before.
        assert_eq!(edges, plain);
        return;
    }
    // The quad's diagonal runs through the middle of the frame: drawn dark; inside a triangle,
    // the floor as before.
    let mut dark_on_diagonal = 0;
    for y in 20..76 {
        let row: Vec<f64> = (0..96).map(|x| pixel(&edges, x, y)[0]).collect();
        if row.iter().any(|&v| v < 0.1) && pixel(&plain, 48, y)[0] > 0.4 {
            dark_on_diagonal += 1;
        }
    }
    assert!(
        dark_on_diagonal > 30,
        "{dark_on_diagonal} rows cross an edge"
    );
    assert_close(
        pixel_at(&edges, 0.5, 0.75),
        pixel_at(&plain, 0.5, 0.75),
        ONE_LEVEL,
        "inside a triangle",
    );
}

#[test]
fn a_moving_frame_is_drawn_small_and_scaled_up_to_the_frame() {
    let (_dir, mut renderer) = renderer_for(&floor_scene(), 96);
    let whole = renderer.render().unwrap();
    let moving = renderer.render_divided(4).unwrap();
    assert_eq!(moving.dimensions(), whole.dimensions());
    // Inside the floor the colour is flat, so the small frame scaled up is the same there.
    assert_close(
        pixel_at(&moving, 0.5, 0.5),
        pixel_at(&whole, 0.5, 0.5),
        2.0 * ONE_LEVEL,
        "the floor's middle",
    );
    // Its edges are soft: more pixels between floor and background than the whole frame has.
    let between = |image: &image::RgbaImage| {
        image
            .pixels()
            .filter(|p| (20..110).contains(&p.0[0]))
            .count()
    };
    assert!(
        between(&moving) > 2 * between(&whole),
        "{} soft edge pixels against {}",
        between(&moving),
        between(&whole)
    );
}
