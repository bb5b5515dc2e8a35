//! What the graphics device refuses becomes a reported error, never a panic: each case asks for
//! a device with one limit set below what the scene needs. Also what every clone of a device
//! shares: its errors and the values made once for it.

mod common;

use std::sync::Arc;

use common::{QUAD_OBJ, folder_with, load};
use phong::render::{Gpu, RenderError, RenderSettings, SceneRenderer};

/// The device made, or `None` (after saying so) on a machine with no adapter, which CI must have.
fn or_skip(made: Result<Gpu, RenderError>) -> Option<Gpu> {
    match made {
        Ok(gpu) => Some(gpu),
        Err(e) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI must have a graphics adapter: {e}"
            );
            eprintln!("skipped: {e}");
            None
        }
    }
}

/// A device like the adapter's, with `shrink` applied to its limits; `None` without an adapter.
fn smaller_gpu(shrink: impl Fn(&mut wgpu::Limits)) -> Option<Gpu> {
    or_skip(Gpu::headless_limited(|adapter| {
        let mut limits = adapter.limits();
        shrink(&mut limits);
        limits
    }))
}

#[test]
fn a_shared_value_is_made_once_per_device_and_a_failed_make_stores_nothing() {
    let Some(gpu) = or_skip(Gpu::headless()) else {
        return;
    };
    let refused = gpu.shared::<u32>(|| Err("refused".into()));
    assert_eq!(refused, Err("refused".to_string()));
    let made = gpu.clone().shared(|| Ok(7u32)).unwrap();
    let again = gpu.shared::<u32>(|| panic!("made twice")).unwrap();
    assert!(Arc::ptr_eq(&made, &again), "a clone shares the device's");
    assert_eq!(
        *gpu.shared(|| Ok("a type of its own")).unwrap(),
        "a type of its own"
    );
}

#[test]
fn errors_nothing_catches_are_kept_not_panicked_on() {
    let Some(gpu) = or_skip(Gpu::headless()) else {
        return;
    };
    // A buffer mapped for reading cannot also be a vertex buffer: a validation error.
    let invalid = || wgpu::BufferDescriptor {
        label: Some("invalid on purpose"),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::VERTEX,
        mapped_at_creation: false,
    };
    let _invalid = gpu.device.create_buffer(&invalid());
    let errors = gpu.take_errors();
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        gpu.take_errors().is_empty(),
        "taken errors are not reported twice"
    );
    let caught = gpu.scoped(|| gpu.device.create_buffer(&invalid()));
    assert!(caught.is_err());
    assert!(
        gpu.take_errors().is_empty(),
        "a scope keeps its error to itself"
    );
}

fn gpu_error(result: Result<impl Sized, RenderError>) -> String {
    match result {
        Err(RenderError::Gpu(message)) => message,
        Err(other) => panic!("expected a GPU error, got: {other}"),
        Ok(_) => panic!("expected a GPU error, the frame drew"),
    }
}

const SCENE: &str = "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
    lights: [Point(position: (0, 0, 2))],
    objects: [(obj: \"quad.obj\", material: Inline(diffuse: (1, 1, 1), texture: \"big.png\"))])";

#[test]
fn a_texture_larger_than_the_device_takes_is_reported() {
    let Some(gpu) = smaller_gpu(|l| l.max_texture_dimension_2d = 64) else {
        return;
    };
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", SCENE)]);
    image::RgbaImage::new(128, 128)
        .save(dir.path().join("big.png"))
        .unwrap();
    // Loaded against every WebGPU device's limits, so only the device itself can refuse it.
    let scene = load(&dir.path().join("scene.ron"));
    let mut renderer = SceneRenderer::new(gpu, &scene, RenderSettings::sized(32, 32, 1)).unwrap();
    let message = gpu_error(renderer.render());
    assert!(
        message.contains("a 128x128 texture is larger than the 64 pixels a side the device takes"),
        "{message}"
    );
    // Reported once: the next frame draws without it.
    assert!(renderer.render().is_ok());
}

/// An OBJ of one strip of `triangles` triangles, 20 units wide from `x` and one unit high per
/// pair of triangles: three vertices each once read, as every corner gets its face's normal.
fn strip_obj(triangles: usize, x: i32) -> String {
    let mut obj = String::new();
    for i in 0..=triangles / 2 {
        obj.push_str(&format!("v {x} {i} 0\nv {} {i} 0\n", x + 20));
    }
    for i in 0..triangles {
        let a = i + 1;
        obj.push_str(&format!("f {} {} {}\n", a, a + 1, a + 2));
    }
    obj
}

#[test]
fn a_mesh_larger_than_the_device_buffers_is_reported() {
    let Some(gpu) = smaller_gpu(|l| l.max_buffer_size = 20_000) else {
        return;
    };
    // A strip of 1000 triangles: 3000 vertices of 32 bytes, more than one 20,000-byte buffer.
    let obj = strip_obj(1000, 0);
    let scene = "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
        lights: [Point(position: (0, 0, 2))], objects: [(obj: \"strip.obj\")])";
    let dir = folder_with(&[("strip.obj", &obj), ("scene.ron", scene)]);
    let scene = load(&dir.path().join("scene.ron"));
    let mut renderer = SceneRenderer::new(gpu, &scene, RenderSettings::sized(32, 32, 1)).unwrap();
    let message = gpu_error(renderer.render());
    assert!(
        message.contains(
            "a mesh of 3000 vertices needs a 96000-byte buffer, more than the 20000 bytes"
        ),
        "{message}"
    );
}

#[test]
fn meshes_that_fit_alone_but_not_together_draw_those_that_fit_and_report_the_rest() {
    let Some(gpu) = smaller_gpu(|l| l.max_buffer_size = 20_000) else {
        return;
    };
    // Two strips of 110 triangles: 330 vertices of 32 bytes, 10,560 bytes apiece: each fits one
    // 20,000-byte buffer, the two do not. A directional light, so no marker cube is drawn.
    let scene = "Scene(camera: (eye: (0, 55, 150), target: (0, 55, 0), far: 400),
        lights: [Directional(direction: (0, 0, -1))],
        objects: [(obj: \"left.obj\", material: Preset(\"gold\")), (obj: \"right.obj\", material: Preset(\"gold\"))])";
    let dir = folder_with(&[
        ("left.obj", &strip_obj(110, -25)),
        ("right.obj", &strip_obj(110, 5)),
        ("scene.ron", scene),
    ]);
    let scene = load(&dir.path().join("scene.ron"));
    let mut renderer = SceneRenderer::new(gpu, &scene, RenderSettings::sized(64, 64, 1)).unwrap();
    let message = gpu_error(renderer.render());
    assert!(
        message.contains(
            "the scene's meshes need more than the 20000 bytes one buffer of the device holds; a mesh of 330 vertices past them is not drawn"
        ),
        "{message}"
    );
    // Reported once; the first strip is drawn (gold on the left half), the second is not.
    let image = renderer.render().unwrap();
    let background = *image.get_pixel(63, 0);
    let gold_in = |mut columns: std::ops::Range<u32>| {
        columns.any(|x| (0..64).any(|y| *image.get_pixel(x, y) != background))
    };
    assert!(gold_in(0..32), "the strip that fits is drawn");
    assert!(!gold_in(32..64), "the one past the buffer is not");
}

#[test]
fn uniform_buffers_smaller_than_the_shader_needs_refuse_the_pass_clearly() {
    let Some(gpu) = smaller_gpu(|l| l.max_uniform_buffer_binding_size = 1024) else {
        return;
    };
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"quad.obj\")])",
        ),
    ]);
    let scene = load(&dir.path().join("scene.ron"));
    let message = gpu_error(SceneRenderer::new(
        gpu,
        &scene,
        RenderSettings::sized(32, 32, 1),
    ));
    assert!(
        message.contains("the Phong pass cannot be set up"),
        "{message}"
    );
}

#[test]
fn more_entities_than_one_buffer_holds_are_reported_once_and_the_rest_drawn() {
    // Buffers of 12,800 bytes at most: the frame's readback (10 rows of 300 pixels of 4 bytes,
    // each row padded to 1,280) just fits, and 200 instance records of 64 bytes (`gpu_types`'
    // own tests hold the size). The scene has 300 tall quads side by side, one a pixel, each
    // moving.
    let Some(gpu) = smaller_gpu(|l| l.max_buffer_size = 1280 * 10) else {
        return;
    };
    let objects: String = (0..300)
        .map(|i| {
            format!(
                "(obj: \"quad.obj\", transform: (translate: ({i}, 0, 0), scale: (0.45, 5, 1)),
                animations: [Oscillate(direction: (0, 1, 0), amplitude: 0.01, period: 10)]),"
            )
        })
        .collect();
    // 300 units across 300 pixels: 10 units high at 8 away.
    let scene = format!(
        "Scene(camera: (eye: (149.5, 0, 8), target: (149.5, 0, 0), fov_y: 64.0108),
            lights: [Directional(direction: (0, 0, -1))], objects: [{objects}])"
    );
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", &scene)]);
    let scene = load(&dir.path().join("scene.ron"));
    let mut renderer = SceneRenderer::new(gpu, &scene, RenderSettings::sized(300, 10, 1)).unwrap();
    let message = gpu_error(renderer.render());
    assert!(
        message.contains(
            "300 entities are more than the 200 one buffer of this device holds; those past them are not drawn"
        ),
        "{message}"
    );
    // Said once, though every quad moves every frame; the first 200 quads are drawn, the last
    // 100 not.
    renderer.set_time(1.0);
    let image = renderer.render().expect("the next frame draws");
    let lit = |x0: u32, x1: u32| {
        (x0..x1)
            .filter(|&x| image.get_pixel(x, 5).0[..3].iter().any(|&c| c > 40))
            .count()
    };
    assert!(
        lit(0, 198) > 190,
        "the first quads are drawn: {}",
        lit(0, 198)
    );
    assert_eq!(lit(202, 300), 0, "the quads past the buffer are not");
}
