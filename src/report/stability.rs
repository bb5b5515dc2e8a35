//! The stability suite: stiff and extreme inputs, each of which must either render with every
//! component and every pixel finite and sensible, or be refused with a clear error. Pixels are
//! read from a 32-bit float target, so a NaN or infinity cannot hide in an 8-bit clamp.
//!
//! `phong report --stability` prints one row per case; `tests/stability.rs` asserts them all.

use std::fmt::Write as _;

use bevy_ecs::prelude::*;

use crate::assets;
use crate::core::transform::Transform;
use crate::ecs::components::{Camera, Light, WorldMatrices};
use crate::render::{Gpu, SceneRenderer};

/// One extreme input and what the engine must do with it.
pub struct Case {
    pub name: &'static str,
    /// What the engine does here, and why (the guard, clamp or check that handles it).
    pub handling: &'static str,
    run: fn() -> Result<String, String>,
}

pub struct CaseResult {
    pub name: &'static str,
    pub handling: &'static str,
    pub passed: bool,
    /// What happened: the render's numbers, or the error the input got.
    pub outcome: String,
}

pub fn run(case: &Case) -> CaseResult {
    let (passed, outcome) = match (case.run)() {
        Ok(outcome) => (true, outcome),
        Err(failure) => (false, failure),
    };
    CaseResult {
        name: case.name,
        handling: case.handling,
        passed,
        outcome,
    }
}

pub fn markdown(results: &[CaseResult]) -> String {
    let mut out =
        String::from("| case | result | outcome | handling |\n| --- | --- | --- | --- |\n");
    for r in results {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} |",
            r.name,
            if r.passed { "pass" } else { "FAIL" },
            r.outcome.replace('|', "\\|").replace('\n', " "),
            r.handling
        );
    }
    out
}

const QUAD: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";
const CUBE: &str = "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n\
f 1 2 3 4\nf 6 5 8 7\nf 2 6 7 3\nf 5 1 4 8\nf 4 3 7 8\nf 5 6 2 1\n";

/// A scene of one object looking down -z, with one light.
fn scene(camera: &str, light: &str, objects: &str) -> String {
    format!(
        "Scene(camera: ({camera}), background: (0, 0, 0), lights: [{light}], objects: [{objects}])"
    )
}

const CAMERA: &str = "eye: (0, 0, 4), target: (0, 0, 0)";
const LIGHT: &str = "Point(position: (1, 1, 3), marker: false)";

fn object(obj: &str, extra: &str) -> String {
    format!("(obj: \"{obj}\", material: Preset(\"pearl\"), {extra})")
}

/// What a probe render found.
struct Probe {
    pixels: Vec<[f32; 4]>,
    world: World,
}

impl Probe {
    fn lit_pixels(&self) -> usize {
        self.pixels
            .iter()
            .filter(|p| p[..3].iter().any(|c| *c != 0.0))
            .count()
    }

    fn max_value(&self) -> f32 {
        self.pixels
            .iter()
            .flat_map(|p| p[..3].iter().copied())
            .fold(0.0, f32::max)
    }

    fn summary(&self) -> String {
        format!(
            "rendered finite: {} of {} pixels lit, brightest {:.3e}",
            self.lit_pixels(),
            self.pixels.len(),
            self.max_value()
        )
    }
}

/// Loads and renders a scene written into a temp folder, at `seconds` of scene time, and checks
/// that every pixel and every component is finite.
fn probe(
    files: &[(&str, &str)],
    scene: &str,
    size: (u32, u32),
    seconds: f64,
) -> Result<Probe, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    for (name, text) in files.iter().chain([&("scene.ron", scene)]) {
        std::fs::write(dir.path().join(name), text).map_err(|e| e.to_string())?;
    }
    // Errors name files relative to the case's folder, which is temporary.
    let folder = format!("{}/", dir.path().display());
    let loaded = assets::load_scene(&dir.path().join("scene.ron"))
        .map_err(|p| format!("refused: {p}").replace(&folder, ""))?;
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let mut renderer =
        SceneRenderer::probing(gpu, &loaded, size.0, size.1).map_err(|e| e.to_string())?;
    renderer.set_time(seconds);
    let pixels = renderer.render_float().map_err(|e| e.to_string())?;
    if let Some((i, p)) = pixels
        .iter()
        .enumerate()
        .find(|(_, p)| !p.iter().all(|c| c.is_finite()))
    {
        return Err(format!("pixel {i} is {p:?}"));
    }
    let mut world = std::mem::take(&mut renderer.world);
    check_components(&mut world)?;
    Ok(Probe { pixels, world })
}

fn check_components(world: &mut World) -> Result<(), String> {
    for t in world.query::<&Transform>().iter(world) {
        if !(t.translation.is_finite() && t.rotation.is_finite() && t.scale.is_finite()) {
            return Err(format!("a transform is not finite: {t:?}"));
        }
    }
    for m in world.query::<&WorldMatrices>().iter(world) {
        if let Ok(m) = m.0
            && !(m.model().is_finite() && m.normal.is_finite())
        {
            return Err("drawn matrices are not finite".into());
        }
    }
    for c in world.query::<&Camera>().iter(world) {
        if !(c.eye.is_finite() && c.target.is_finite() && c.up.is_finite()) {
            return Err(format!("the camera is not finite: {c:?}"));
        }
    }
    for l in world.query::<&Light>().iter(world) {
        if !(l.ambient.is_finite() && l.diffuse.is_finite() && l.specular.is_finite()) {
            return Err(format!("a light is not finite: {l:?}"));
        }
    }
    Ok(())
}

/// The case passes when the scene renders finite and something of it shows.
fn renders_visible(
    files: &[(&str, &str)],
    scene: &str,
    size: (u32, u32),
) -> Result<String, String> {
    let probe = probe(files, scene, size, 0.0)?;
    if probe.lit_pixels() == 0 {
        return Err(format!("nothing visible: {}", probe.summary()));
    }
    Ok(probe.summary())
}

/// The case passes when loading refuses the scene with a message holding `needle`.
fn refused(files: &[(&str, &str)], scene: &str, needle: &str) -> Result<String, String> {
    match probe(files, scene, (8, 8), 0.0) {
        Err(message) if message.starts_with("refused: ") && message.contains(needle) => Ok(message),
        Err(message) => Err(format!("wrong failure: {message}")),
        Ok(probe) => Err(format!("accepted: {}", probe.summary())),
    }
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "degenerate triangles (zero area, collinear, repeated vertex)",
            handling: "faces whose Newell normal vanishes are dropped at load with a warning: they cover no pixel and have no direction to light",
            run: || {
                let obj =
                    "v -1 -1 0\nv 1 -1 0\nv 2 -1 0\nv 1 1 0\nf 1 2 3\nf 1 1 4\nf 2 2 2\nf 1 2 4\n";
                renders_visible(
                    &[("d.obj", obj)],
                    &scene(CAMERA, LIGHT, &object("d.obj", "")),
                    (64, 64),
                )
            },
        },
        Case {
            name: "zero-length and NaN normals in the file",
            handling: "replaced at load by the face's Newell normal, with a warning; the shader's normalize has a fallback too",
            run: || {
                let obj =
                    "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nvn 0 0 0\nvn nan nan nan\nf 1//1 2//2 3//1\n";
                renders_visible(
                    &[("n.obj", obj)],
                    &scene(CAMERA, LIGHT, &object("n.obj", "")),
                    (64, 64),
                )
            },
        },
        Case {
            name: "non-planar and concave polygons",
            handling: "Newell's method gives the average plane's normal for both; polygons are fan-split from their first vertex",
            run: || {
                let obj = "v 0 0 0\nv 2 0 0\nv 1 0.5 0\nv 2 2 0.3\nv 0 2 -0.3\nf 1 2 3 4 5\n";
                renders_visible(
                    &[("p.obj", obj)],
                    &scene(
                        "eye: (1, 1, 5), target: (1, 1, 0)",
                        LIGHT,
                        &object("p.obj", ""),
                    ),
                    (64, 64),
                )
            },
        },
        Case {
            name: "huge coordinates (1e7) with the camera framed on them",
            handling: "matrices in f32 keep relative precision; the normal matrix is computed in f64 and rescaled; reversed-Z depth",
            run: || {
                let camera = "eye: (1e7, 1e7, 1.4e7), target: (1e7, 1e7, 1e7), near: 1e4, far: 1e8";
                let cube = object(
                    "c.obj",
                    "transform: (translate: (1e7, 1e7, 1e7), scale: (1e6, 1e6, 1e6))",
                );
                let light = "Point(position: (1.2e7, 1.2e7, 1.3e7), marker: false)";
                renders_visible(&[("c.obj", CUBE)], &scene(camera, light, &cube), (64, 64))
            },
        },
        Case {
            name: "tiny coordinates (1e-7) with the camera framed on them",
            handling: "as for huge ones: only ratios matter to f32, and near may be as small as the scene needs",
            run: || {
                let camera = "eye: (0, 0, 4e-7), target: (0, 0, 0), near: 1e-8, far: 1e-5";
                let cube = object("c.obj", "transform: (scale: (1e-7, 1e-7, 1e-7))");
                let light = "Point(position: (1e-7, 1e-7, 3e-7), marker: false)";
                renders_visible(&[("c.obj", CUBE)], &scene(camera, light, &cube), (64, 64))
            },
        },
        Case {
            name: "extreme aspect ratio (1000:1)",
            handling: "the projection takes any positive aspect; sizes are checked (1..=16384 a side)",
            // The quad is stretched to span the view, which is 1000 times wider than high.
            run: || {
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(
                        CAMERA,
                        LIGHT,
                        &object("q.obj", "transform: (scale: (2000, 1, 1))"),
                    ),
                    (1000, 1),
                )
            },
        },
        Case {
            name: "near 1e-6 and far 1e9: two surfaces 1e-3 apart at distance 10",
            handling: "reversed-Z with a 32-bit float depth buffer keeps about 2^-23 relative precision at every distance, so surfaces 1e-4 of their distance apart still sort; the nearer (red) must win everywhere",
            run: || {
                let camera = "eye: (0, 0, 10), target: (0, 0, 0), near: 1e-6, far: 1e9";
                let objects = "(obj: \"q.obj\", material: Inline(emission: (1, 0, 0))), \
                    (obj: \"q.obj\", transform: (translate: (0, 0, -0.001)), material: Inline(emission: (0, 1, 0)))";
                let probe = probe(
                    &[("q.obj", QUAD)],
                    &scene(camera, LIGHT, objects),
                    (64, 64),
                    0.0,
                )?;
                let green = probe.pixels.iter().filter(|p| p[1] > 0.0).count();
                let red = probe.pixels.iter().filter(|p| p[0] > 0.0).count();
                if green > 0 || red == 0 {
                    return Err(format!(
                        "{red} red and {green} green pixels: depth did not sort"
                    ));
                }
                Ok(format!("{red} red pixels, 0 green: {}", probe.summary()))
            },
        },
        Case {
            name: "shininess 0 (pow(0, 0))",
            handling: "the shader and the reference take pow(x, 0) as 1 for every x, 0 included",
            run: || {
                let obj = object("q.obj", "");
                let objects = obj.replace(
                    "Preset(\"pearl\")",
                    "Inline(diffuse: (0.5, 0.5, 0.5), specular: (0.5, 0.5, 0.5), shininess: 0)",
                );
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, LIGHT, &objects),
                    (64, 64),
                )
            },
        },
        Case {
            name: "shininess 1e6",
            handling: "pow of a base below 1 underflows to 0 and of 1 stays 1: a pin-point highlight, finite",
            run: || {
                let objects = object("q.obj", "").replace(
                    "Preset(\"pearl\")",
                    "Inline(diffuse: (0.5, 0.5, 0.5), specular: (1, 1, 1), shininess: 1e6)",
                );
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, LIGHT, &objects),
                    (64, 64),
                )
            },
        },
        Case {
            name: "light exactly on a surface",
            handling: "the direction to the light is normalized with a fallback (the normal): such points are fully lit rather than NaN",
            run: || {
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(
                        CAMERA,
                        "Point(position: (0, 0, 0), marker: false)",
                        &object("q.obj", ""),
                    ),
                    (64, 64),
                )
            },
        },
        Case {
            name: "light inside an object",
            handling: "no shadows: faces lit from behind get only ambient, as the two-sided rule turns their normals to the viewer",
            run: || {
                renders_visible(
                    &[("c.obj", CUBE)],
                    &scene(
                        "eye: (3, 2, 4), target: (0, 0, 0)",
                        "Point(position: (0, 0, 0), marker: false)",
                        &object("c.obj", ""),
                    ),
                    (64, 64),
                )
            },
        },
        Case {
            name: "light at the camera",
            handling: "nothing special: L equals V, and the marker cube (drawn around the eye) is hidden by the near plane",
            run: || {
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, "Point(position: (0, 0, 4))", &object("q.obj", "")),
                    (64, 64),
                )
            },
        },
        Case {
            name: "zero light intensity",
            handling: "every term is 0: the surface is black (emission aside), which is the right answer",
            run: || {
                let light = "Point(position: (1, 1, 3), ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0), marker: false)";
                let objects = "(obj: \"q.obj\", material: Preset(\"pearl\")), (obj: \"q.obj\", transform: (translate: (0, 0, -1), scale: (3, 3, 1)), material: Inline(emission: (0.2, 0.2, 0.2)))";
                renders_visible(&[("q.obj", QUAD)], &scene(CAMERA, light, objects), (64, 64))
            },
        },
        Case {
            name: "huge light intensity (1e6)",
            handling: "f32 arithmetic has headroom to 3e38; an 8-bit target clamps to white, a float target keeps the value",
            run: || {
                let light = "Point(position: (1, 1, 3), ambient: (1e6, 1e6, 1e6), diffuse: (1e6, 1e6, 1e6), specular: (1e6, 1e6, 1e6), marker: false)";
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, light, &object("q.obj", "")),
                    (64, 64),
                )
            },
        },
        Case {
            name: "zero scale",
            handling: "the model matrix is singular, so normals are undefined: the part is not drawn, with a warning; the rest of the scene is",
            run: || {
                let objects = format!(
                    "{}, {}",
                    object("q.obj", "transform: (scale: (0, 0, 0))"),
                    object("q.obj", "transform: (translate: (0, 0, -1))")
                );
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, LIGHT, &objects),
                    (64, 64),
                )
            },
        },
        Case {
            name: "negative scale (mirror)",
            handling: "the normal matrix follows the geometry and the shader flips its front-face test where the determinant is negative",
            run: || {
                renders_visible(
                    &[("c.obj", CUBE)],
                    &scene(
                        "eye: (3, 2, 4), target: (0, 0, 0)",
                        LIGHT,
                        &object("c.obj", "transform: (scale: (-1, 1, 1))"),
                    ),
                    (64, 64),
                )
            },
        },
        Case {
            name: "non-uniform scale",
            handling: "lit through the inverse-transpose normal matrix (tests check perpendicularity)",
            run: || {
                renders_visible(
                    &[("c.obj", CUBE)],
                    &scene(
                        "eye: (3, 2, 4), target: (0, 0, 0)",
                        LIGHT,
                        &object("c.obj", "transform: (scale: (2, 0.1, 1))"),
                    ),
                    (64, 64),
                )
            },
        },
        Case {
            name: "singular matrix (one axis scaled to 0)",
            handling: "as zero scale: |det| over the column lengths below 1e-9 means not drawn, with a warning",
            run: || {
                let objects = format!(
                    "{}, {}",
                    object("c.obj", "transform: (scale: (1, 0, 1))"),
                    object("q.obj", "transform: (translate: (0, 0, -2))")
                );
                renders_visible(
                    &[("c.obj", CUBE), ("q.obj", QUAD)],
                    &scene(CAMERA, LIGHT, &objects),
                    (64, 64),
                )
            },
        },
        Case {
            name: "NaN in a transform",
            handling: "refused when the scene is read, naming the field",
            run: || {
                refused(
                    &[("q.obj", QUAD)],
                    &scene(
                        CAMERA,
                        LIGHT,
                        &object("q.obj", "transform: (translate: (NaN, 0, 0))"),
                    ),
                    "transform.translate [NaN, 0.0, 0.0] is not finite",
                )
            },
        },
        Case {
            name: "camera eye equal to target",
            handling: "refused: the view has no direction",
            run: || {
                refused(
                    &[],
                    &scene("eye: (1, 1, 1), target: (1, 1, 1)", LIGHT, ""),
                    "camera.eye equals camera.target",
                )
            },
        },
        Case {
            name: "up parallel to the view direction",
            handling: "refused: the look-at basis is undefined (the interactive camera's pitch limit keeps it from happening while orbiting)",
            run: || {
                refused(
                    &[],
                    &scene(
                        "eye: (0, 5, 0), target: (0, 0, 0), up: (0, 1, 0)",
                        LIGHT,
                        "",
                    ),
                    "camera.up is zero or parallel",
                )
            },
        },
        Case {
            name: "fov 0 degrees",
            handling: "refused: the projection needs 0 < fov < 180",
            run: || {
                refused(
                    &[],
                    &scene("eye: (0, 0, 4), target: (0, 0, 0), fov_y: 0", LIGHT, ""),
                    "camera.fov_y 0 must lie strictly between 0 and 180",
                )
            },
        },
        Case {
            name: "fov 179 degrees",
            handling: "allowed: tan(89.5°) is finite; the view is an extreme wide angle",
            // At 179 degrees the view is 229 units high one unit away: the quad is made big.
            run: || {
                renders_visible(
                    &[("q.obj", QUAD)],
                    &scene(
                        "eye: (0, 0, 1), target: (0, 0, 0), fov_y: 179",
                        LIGHT,
                        &object("q.obj", "transform: (scale: (100, 100, 1))"),
                    ),
                    (64, 64),
                )
            },
        },
        Case {
            name: "camera smoothing with frame times 0 and 10 s",
            handling: "exact exponential decay: dt = 0 leaves the view, a huge dt lands on the goal, never past it",
            run: || {
                use crate::core::camera::{CameraController, CameraInput, ViewInfo};
                let view = ViewInfo {
                    fov_y_degrees: 45.0,
                    aspect: 1.0,
                    viewport_height_px: 600.0,
                    scene_bounds: None,
                };
                let mut camera = CameraController::new(
                    glam::DVec3::new(0.0, 0.0, 4.0),
                    glam::DVec3::ZERO,
                    glam::Vec3::Y,
                );
                let start = camera.eye();
                camera.update(
                    &CameraInput {
                        zoom_steps: 5.0,
                        ..Default::default()
                    },
                    0.0,
                    &view,
                );
                if camera.eye() != start {
                    return Err("dt = 0 moved the camera".into());
                }
                camera.update(&CameraInput::default(), 10.0, &view);
                let eye = camera.eye();
                if !eye.is_finite() || !camera.is_settled() {
                    return Err(format!(
                        "after 10 s: eye {eye}, settled {}",
                        camera.is_settled()
                    ));
                }
                Ok(format!(
                    "dt 0: unmoved; dt 10 s: settled at distance {:.4}",
                    eye.length()
                ))
            },
        },
        Case {
            name: "animation time 1e9 s",
            handling: "scene time is f64 and every curve wraps it by its period before anything becomes f32",
            run: || {
                let objects = object(
                    "c.obj",
                    "animations: [Orbit(center: (0, 0, 0), axis: (0, 1, 0), radius: 0.5, period: 7.3), Spin(axis: (1, 1, 0), period: 3.1)]",
                );
                let mut probe = probe(
                    &[("c.obj", CUBE)],
                    &scene("eye: (3, 2, 6), target: (0, 0, 0)", LIGHT, &objects),
                    (64, 64),
                    1e9,
                )?;
                let mut world = std::mem::take(&mut probe.world);
                let mut cubes =
                    world.query_filtered::<&Transform, With<crate::ecs::components::MeshId>>();
                let radius = cubes
                    .iter(&world)
                    .next()
                    .map_or(0.0, |t| t.translation.length());
                if (radius - 0.5).abs() > 1e-5 {
                    return Err(format!("at 1e9 s the orbit radius is {radius}"));
                }
                Ok(format!(
                    "orbit radius {radius:.7} at 1e9 s; {}",
                    probe.summary()
                ))
            },
        },
        Case {
            name: "an empty scene",
            handling: "draws the background; no pipeline is even built",
            run: || {
                let probe = probe(&[], &scene(CAMERA, LIGHT, ""), (16, 16), 0.0)?;
                match probe.lit_pixels() {
                    0 => Ok(probe.summary()),
                    lit => Err(format!("{lit} pixels lit in an empty scene")),
                }
            },
        },
        Case {
            name: "10,000 lights",
            handling: "refused, naming the limit: the shader's light array holds 16",
            run: || {
                let lights = vec!["Point(position: (0, 1, 0))"; 10_000].join(", ");
                refused(
                    &[],
                    &format!("Scene(camera: ({CAMERA}), lights: [{lights}])"),
                    "10000 lights; at most 16",
                )
            },
        },
    ]
}
