//! The stability suite: stiff and extreme inputs, each of which must either render with every
//! component and every pixel finite and as its `handling` says, or be refused with a clear error.
//! Pixels are read from a 32-bit float target, so a NaN or infinity cannot hide in an 8-bit
//! clamp, and every render is held to the f64 reference (`crate::reference`) off its
//! silhouettes, besides the case's own claim checked against an exact value.
//!
//! One table: `tests/stability.rs` makes a test of each case, `phong report --stability` prints
//! them as rows.

use std::fmt::Write as _;
use std::path::Path;

use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3, Vec3};

use super::exact;
use super::{ErrorStats, db};
use crate::assets::{self, AssetCache, Limits};
use crate::core::camera::{CameraController, CameraInput, ViewInfo};
use crate::core::error::Problems;
use crate::core::transform::{SingularTransform, Transform};
use crate::ecs::components::{Camera, Light, MeshId, Meshes, WorldMatrices};
use crate::reference::{ReferenceSettings, render_reference};
use crate::render::{Gpu, PhongRenderer, SceneRenderer};

/// One extreme input and what the engine must do with it.
pub struct Case {
    pub name: &'static str,
    /// What the engine does here, and why (the guard, clamp or check that handles it): what the
    /// case checks.
    pub handling: &'static str,
    run: fn(&Gpu) -> Result<String, String>,
}

pub struct CaseResult {
    pub name: &'static str,
    pub handling: &'static str,
    pub passed: bool,
    /// What happened: the render's numbers, or the error the input got.
    pub outcome: String,
}

/// Runs `case` on `gpu`: the cases of one run share a device, as every renderer of a process
/// does.
pub fn run(case: &Case, gpu: &Gpu) -> CaseResult {
    let (passed, outcome) = match (case.run)(gpu) {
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

/// The masked PSNR every render must reach against the f64 reference.
const REFERENCE_DB: f64 = 50.0;

const QUAD: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";
const CUBE: &str = "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n\
f 1 2 3 4\nf 6 5 8 7\nf 2 6 7 3\nf 5 1 4 8\nf 4 3 7 8\nf 5 6 2 1\n";

/// A scene of objects on a black background, with one light.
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

/// Where the case's files seem to be; they are read from memory.
const FOLDER: &str = "case";

/// What a probe render found.
struct Probe {
    width: u32,
    height: u32,
    /// Linear, unclamped.
    pixels: Vec<[f32; 4]>,
    world: World,
    warnings: Vec<String>,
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
            "{} of {} pixels lit, brightest {:.3e}",
            self.lit_pixels(),
            self.pixels.len(),
            self.max_value()
        )
    }

    /// The render against the f64 reference of the same World, off silhouettes, with both
    /// clamped to 0..=1 as an 8-bit target would: at least [`REFERENCE_DB`].
    fn against_reference(&mut self) -> Result<String, String> {
        let truth = render_reference(
            &mut self.world,
            ReferenceSettings {
                width: self.width,
                height: self.height,
                samples_per_axis: 1,
            },
        );
        let clamped: Vec<[f64; 3]> = self
            .pixels
            .iter()
            .map(|p| [0, 1, 2].map(|c| f64::from(p[c]).clamp(0.0, 1.0)))
            .collect();
        let stats = ErrorStats::between(&clamped, &truth, |i| !truth.edges[i]);
        if stats.psnr_db >= REFERENCE_DB {
            Ok(format!(
                "{} dB from the f64 reference off silhouettes",
                db(stats.psnr_db)
            ))
        } else {
            Err(format!(
                "{} dB from the f64 reference off silhouettes (at least {REFERENCE_DB} needed), worst {:.4}",
                db(stats.psnr_db),
                stats.max_abs
            ))
        }
    }

    /// The entity of the part named `name`.
    fn part(&mut self, name: &str) -> Option<Entity> {
        let mut parts = self.world.query::<(Entity, &Name, &MeshId)>();
        parts
            .iter(&self.world)
            .find(|(_, n, _)| n.as_str() == name)
            .map(|(e, _, _)| e)
    }

    fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        let p = self.pixels[(y * self.width + x) as usize];
        [p[0], p[1], p[2]]
    }
}

/// Loads a scene from memory and renders it at `seconds` of scene time, checking that every
/// pixel and every component is finite.
fn probe(
    gpu: &Gpu,
    files: &[(&str, &str)],
    scene: &str,
    size: (u32, u32),
    seconds: f64,
) -> Result<Probe, String> {
    let folder = Path::new(FOLDER);
    let scene_file = ("scene.ron", scene);
    let memory = files
        .iter()
        .chain([&scene_file])
        .map(|(name, text)| (folder.join(name), text.as_bytes().to_vec()));
    let mut cache = AssetCache::in_memory(Limits::default(), memory);
    let loaded = assets::load_scene_cached(&folder.join("scene.ron"), &mut cache)
        // What refused it: the warnings a refused load also gives are not the case's outcome.
        .map_err(|p| {
            let errors = Problems::from(p.errors);
            format!("refused: {errors}").replace(&format!("{FOLDER}/"), "")
        })?;
    let mut renderer =
        SceneRenderer::probing(gpu.clone(), &loaded, size.0, size.1).map_err(|e| e.to_string())?;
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
    Ok(Probe {
        width: size.0,
        height: size.1,
        pixels,
        world,
        warnings: loaded.warnings.iter().map(|w| w.to_string()).collect(),
    })
}

fn check_components(world: &mut World) -> Result<(), String> {
    for t in world.query::<&Transform>().iter(world) {
        if !(t.translation.is_finite() && t.rotation.is_finite() && t.scale.is_finite()) {
            return Err(format!("a transform is not finite: {t:?}"));
        }
    }
    for m in world.query::<&WorldMatrices>().iter(world) {
        if let Ok(m) = m.0
            && !(m.linear.is_finite() && m.translation.is_finite() && m.normal.is_finite())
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

/// The case passes when the scene renders finite, something of it shows, and it matches the
/// f64 reference.
fn matches_reference(
    gpu: &Gpu,
    files: &[(&str, &str)],
    scene: &str,
    size: (u32, u32),
) -> Result<String, String> {
    let mut probe = probe(gpu, files, scene, size, 0.0)?;
    if probe.lit_pixels() == 0 {
        return Err(format!("nothing visible: {}", probe.summary()));
    }
    let against = probe.against_reference()?;
    Ok(format!("{}; {against}", probe.summary()))
}

/// The case passes when loading refuses the scene with a message holding `needle`.
fn refused(gpu: &Gpu, files: &[(&str, &str)], scene: &str, needle: &str) -> Result<String, String> {
    match probe(gpu, files, scene, (8, 8), 0.0) {
        Err(message) if message.starts_with("refused: ") && message.contains(needle) => Ok(message),
        Err(message) => Err(format!("wrong failure: {message}")),
        Ok(probe) => Err(format!("accepted: {}", probe.summary())),
    }
}

/// Fails with `message` unless `ok`.
fn ensure(ok: bool, message: impl FnOnce() -> String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(message()) }
}

/// How many lines the probe's warnings holding `text` speak of: a warning said of many lines
/// is one summary, `… (N such lines; first at lines …)`.
fn warnings_with(probe: &Probe, text: &str) -> usize {
    probe
        .warnings
        .iter()
        .filter(|w| w.contains(text))
        .map(|w| {
            w.split_once(" (")
                .and_then(|(_, rest)| rest.split_once(" such lines"))
                .and_then(|(count, _)| count.parse().ok())
                .unwrap_or(1)
        })
        .sum()
}

/// The unit normal of a polygon's vector area, summed as cross products over the fan from its
/// first corner: the same vector Newell's method gives the loader, by other arithmetic.
fn vector_area_normal(points: &[DVec3]) -> DVec3 {
    let first = points[0];
    points
        .windows(2)
        .skip(1)
        .map(|pair| (pair[0] - first).cross(pair[1] - first))
        .sum::<DVec3>()
        .normalize()
}

/// A part must be refused as singular, get no uniform slot, and the rest of the scene draw.
fn singular_part_skipped(probe: &mut Probe, part: Entity) -> Result<(), String> {
    let matrices = probe
        .world
        .get::<WorldMatrices>(part)
        .ok_or("the part has no matrices")?;
    ensure(matrices.0 == Err(SingularTransform::Singular), || {
        format!("the part's matrices were {:?}", matrices.0)
    })?;
    let renderer = probe.world.resource::<PhongRenderer>();
    ensure(!renderer.has_slot(part), || {
        "the singular part got a uniform slot".into()
    })
}

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "degenerate triangles (zero area, collinear, repeated vertex)",
            handling: "faces whose Newell normal vanishes are dropped at load with a warning: they cover no pixel and have no direction to light",
            run: |gpu| {
                let obj =
                    "v -1 -1 0\nv 1 -1 0\nv 2 -1 0\nv 1 1 0\nf 1 2 3\nf 1 1 4\nf 2 2 2\nf 1 2 4\n";
                let mut probe = probe(
                    gpu,
                    &[("d.obj", obj)],
                    &scene(CAMERA, LIGHT, &object("d.obj", "")),
                    (64, 64),
                    0.0,
                )?;
                let dropped = warnings_with(&probe, "face has no area; dropped");
                ensure(dropped == 3, || format!("{dropped} faces dropped, not 3"))?;
                let meshes = probe.world.resource::<Meshes>();
                let triangles: usize = meshes.0.iter().map(|m| m.triangle_count()).sum();
                ensure(triangles == 1, || {
                    format!("{triangles} triangles kept, not 1")
                })?;
                Ok(format!(
                    "3 faces dropped, 1 kept; {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "zero-length and NaN normals in the file",
            handling: "replaced at load by the face's Newell normal, with a warning; the shader's normalize has a fallback too",
            run: |gpu| {
                let obj =
                    "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nvn 0 0 0\nvn nan nan nan\nf 1//1 2//2 3//1\n";
                let mut probe = probe(
                    gpu,
                    &[("n.obj", obj)],
                    &scene(CAMERA, LIGHT, &object("n.obj", "")),
                    (64, 64),
                    0.0,
                )?;
                let repaired = warnings_with(&probe, "normal replaced by the face normal");
                ensure(repaired == 1, || {
                    format!("{repaired} faces repaired, not 1")
                })?;
                let meshes = probe.world.resource::<Meshes>();
                let normals: Vec<[f32; 3]> = meshes
                    .0
                    .iter()
                    .flat_map(|m| m.vertices.iter().map(|v| v.normal))
                    .collect();
                ensure(normals.iter().all(|n| *n == [0.0, 0.0, 1.0]), || {
                    format!("normals {normals:?}, not the face's (0, 0, 1)")
                })?;
                Ok(format!(
                    "every normal (0, 0, 1); {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "non-planar and concave polygons",
            handling: "Newell's method gives the average plane's normal for both; a polygon whose fan from its first corner would wind against it (here a U, whose first corner cannot see the notch) is ear-clipped in that plane instead, so every triangle winds the polygon's way",
            run: |gpu| {
                let corners = [
                    [1.0, 3.0, 0.0],
                    [0.0, 3.0, 0.2],
                    [0.0, 0.0, 0.0],
                    [3.0, 0.0, -0.2],
                    [3.0, 3.0, 0.0],
                    [2.0, 3.0, 0.1],
                    [2.0, 1.0, 0.0],
                    [1.0, 1.0, 0.0],
                ];
                let obj: String = corners
                    .iter()
                    .map(|[x, y, z]| format!("v {x} {y} {z}\n"))
                    .chain(["f 1 2 3 4 5 6 7 8\n".to_string()])
                    .collect();
                let mut probe = probe(
                    gpu,
                    &[("p.obj", &obj)],
                    &scene(
                        "eye: (1.5, 1.5, 6), target: (1.5, 1.5, 0)",
                        LIGHT,
                        &object("p.obj", ""),
                    ),
                    (64, 64),
                    0.0,
                )?;
                let expected = vector_area_normal(&corners.map(DVec3::from));
                let mesh = probe.world.resource::<Meshes>().0[0].clone();
                for v in &mesh.vertices {
                    let off = (Vec3::from(v.normal).as_dvec3() - expected).length();
                    ensure(off < 1e-6, || {
                        format!("normal {:?}, the vector area's {expected}", v.normal)
                    })?;
                }
                for t in mesh.indices.chunks_exact(3) {
                    let [a, b, c] = [0, 1, 2]
                        .map(|k| Vec3::from(mesh.vertices[t[k] as usize].position).as_dvec3());
                    let winding = (b - a).cross(c - a).dot(expected);
                    ensure(winding > 0.0, || {
                        format!("a triangle winds against the polygon: {winding}")
                    })?;
                }
                Ok(format!(
                    "Newell normal {expected:.4}, {} triangles all winding with it; {}",
                    mesh.triangle_count(),
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "huge coordinates (1e7) with the camera framed on them",
            handling: "positions are f64 up to the GPU, which sees them relative to the eye; the normal matrix is computed in f64 and rescaled; reversed-Z depth",
            run: |gpu| {
                let camera = "eye: (1e7, 1e7, 1.4e7), target: (1e7, 1e7, 1e7), near: 1e4, far: 1e8";
                let cube = object(
                    "c.obj",
                    "transform: (translate: (1e7, 1e7, 1e7), scale: (1e6, 1e6, 1e6))",
                );
                let light = "Point(position: (1.2e7, 1.2e7, 1.3e7), marker: false)";
                matches_reference(
                    gpu,
                    &[("c.obj", CUBE)],
                    &scene(camera, light, &cube),
                    (64, 64),
                )
            },
        },
        Case {
            name: "tiny coordinates (1e-7) with the camera framed on them",
            handling: "as for huge ones: only ratios matter to f32, and near may be as small as the scene needs",
            run: |gpu| {
                let camera = "eye: (0, 0, 4e-7), target: (0, 0, 0), near: 1e-8, far: 1e-5";
                let cube = object("c.obj", "transform: (scale: (1e-7, 1e-7, 1e-7))");
                let light = "Point(position: (1e-7, 1e-7, 3e-7), marker: false)";
                matches_reference(
                    gpu,
                    &[("c.obj", CUBE)],
                    &scene(camera, light, &cube),
                    (64, 64),
                )
            },
        },
        Case {
            name: "a small scene 1e5, 1e7 and 1e9 units from the origin",
            handling: "positions stay f64 until the shader takes the eye from them in high and low f32 parts: the cube renders as it does at the origin, to one level off its silhouette",
            run: |gpu| {
                let at = |o: f64| {
                    let camera = format!("eye: ({}, 1.5, 4), target: ({o}, 0, 0)", o + 0.7);
                    let light = format!("Point(position: ({}, 2, 3), marker: false)", o + 0.3);
                    let cube = object("c.obj", &format!("transform: (translate: ({o}, 0, 0))"));
                    scene(&camera, &light, &cube)
                };
                let mut origin = probe(gpu, &[("c.obj", CUBE)], &at(0.0), (64, 64), 0.0)?;
                let edges = render_reference(
                    &mut origin.world,
                    ReferenceSettings {
                        width: 64,
                        height: 64,
                        samples_per_axis: 2,
                    },
                )
                .edges;
                let mut worst = 0.0f32;
                for offset in [1e5, 1e7, 1e9] {
                    let far = probe(gpu, &[("c.obj", CUBE)], &at(offset), (64, 64), 0.0)?;
                    for (i, (a, b)) in origin.pixels.iter().zip(&far.pixels).enumerate() {
                        if !edges[i] {
                            worst = (0..3).fold(worst, |w, c| w.max((a[c] - b[c]).abs()));
                        }
                    }
                }
                ensure(worst <= 1.0 / 255.0, || {
                    format!(
                        "a pixel is {:.2} levels off its colour at the origin",
                        worst * 255.0
                    )
                })?;
                Ok(format!(
                    "at most {:.3} levels from the origin's render off silhouettes; origin {}",
                    worst * 255.0,
                    origin.against_reference()?
                ))
            },
        },
        Case {
            name: "extreme aspect ratio (1000:1)",
            handling: "the projection takes any positive aspect; sizes are checked (1..=16384 a side)",
            // The quad is stretched to span the view, which is 1000 times wider than high.
            run: |gpu| {
                matches_reference(
                    gpu,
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
            run: |gpu| {
                let camera = "eye: (0, 0, 10), target: (0, 0, 0), near: 1e-6, far: 1e9";
                let objects = "(obj: \"q.obj\", material: Inline(emission: (1, 0, 0))), \
                    (obj: \"q.obj\", transform: (translate: (0, 0, -0.001)), material: Inline(emission: (0, 1, 0)))";
                let mut probe = probe(
                    gpu,
                    &[("q.obj", QUAD)],
                    &scene(camera, LIGHT, objects),
                    (64, 64),
                    0.0,
                )?;
                let green = probe.pixels.iter().filter(|p| p[1] > 0.0).count();
                let red = probe.pixels.iter().filter(|p| p[0] > 0.0).count();
                ensure(green == 0 && red > 0, || {
                    format!("{red} red and {green} green pixels: depth did not sort")
                })?;
                Ok(format!(
                    "{red} red pixels, 0 green; {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "shininess 0 (pow(0, 0))",
            handling: "the shader and the reference take pow(x, 0) as 1 for every x, 0 included: the whole quad gets the full specular term",
            run: |gpu| {
                let objects = "(obj: \"q.obj\", material: Inline(diffuse: (0.5, 0.5, 0.5), specular: (0.5, 0.5, 0.5), shininess: 0))";
                let mut probe = probe(
                    gpu,
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, LIGHT, objects),
                    (64, 64),
                    0.0,
                )?;
                // Ls · Ks = 1 · 0.5 everywhere on the quad, whatever R·V is.
                let quad: Vec<&[f32; 4]> = probe.pixels.iter().filter(|p| p[0] > 0.0).collect();
                let least = quad
                    .iter()
                    .map(|p| p[0].min(p[1]).min(p[2]))
                    .fold(f32::MAX, f32::min);
                ensure(!quad.is_empty() && least >= 0.5 - 1e-6, || {
                    format!("a quad pixel is {least}, below the specular term 0.5")
                })?;
                Ok(format!(
                    "every one of {} quad pixels at least 0.5; {}",
                    quad.len(),
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "shininess 1e6",
            handling: "pow of a base below 1 underflows to 0 and of 1 stays 1: a pin-point highlight, finite",
            run: |gpu| {
                let objects = "(obj: \"q.obj\", material: Inline(diffuse: (0.5, 0.5, 0.5), specular: (1, 1, 1), shininess: 1e6))";
                let mut probe = probe(
                    gpu,
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, LIGHT, objects),
                    (64, 64),
                    0.0,
                )?;
                // Without the highlight a pixel is at most Ld · Kd = 0.25.
                let highlighted = probe.pixels.iter().filter(|p| p[0] > 0.25 + 1e-6).count();
                ensure(highlighted <= 4, || {
                    format!("{highlighted} pixels in the highlight")
                })?;
                Ok(format!(
                    "{highlighted} pixels in the highlight; {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "light exactly on a surface",
            handling: "the direction to the light is normalized with a fallback (the normal): such points are fully lit rather than NaN",
            run: |gpu| {
                matches_reference(
                    gpu,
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
            handling: "no shadows: faces lit from behind get no diffuse term (N·L < 0); the original program's Phong does not gate the specular term by N·L, so where R·V > 0 a faint highlight remains, as in its shader",
            run: |gpu| {
                let mut probe = probe(
                    gpu,
                    &[("c.obj", CUBE)],
                    &scene(
                        "eye: (3, 2, 4), target: (0, 0, 0)",
                        "Point(position: (0, 0, 0), marker: false)",
                        &object("c.obj", ""),
                    ),
                    (64, 64),
                    0.0,
                )?;
                let pearl = crate::core::material::preset("pearl").map_err(|e| e.to_string())?;
                // The light's default ambient is 0.1. Pearl's specular is grey and its diffuse is
                // not: beyond the ambient, a pixel may hold only a grey highlight.
                let ambient = pearl.ambient * 0.1;
                let cube: Vec<[f32; 4]> = probe
                    .pixels
                    .iter()
                    .copied()
                    .filter(|p| p[0] > 0.0)
                    .collect();
                for p in &cube {
                    let beyond = Vec3::new(p[0], p[1], p[2]) - ambient;
                    let grey = beyond.max_element() - beyond.min_element() < 1e-6;
                    ensure(grey && beyond.min_element() > -1e-6, || {
                        format!(
                            "a cube pixel is {p:?}: not the ambient {ambient} plus a grey highlight"
                        )
                    })?;
                }
                ensure(!cube.is_empty(), || "the cube is not seen".into())?;
                Ok(format!(
                    "all {} cube pixels La·Ka and no diffuse; {}",
                    cube.len(),
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "light at the camera",
            handling: "nothing special: L equals V, and the marker cube (drawn around the eye) is hidden by the near plane",
            run: |gpu| {
                matches_reference(
                    gpu,
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, "Point(position: (0, 0, 4))", &object("q.obj", "")),
                    (64, 64),
                )
            },
        },
        Case {
            name: "zero light intensity",
            handling: "every term is 0: the surface is black (emission aside), which is the right answer",
            run: |gpu| {
                let light = "Point(position: (1, 1, 3), ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0), marker: false)";
                let objects = "(obj: \"q.obj\", material: Preset(\"pearl\")), (obj: \"q.obj\", transform: (translate: (0, 0, -1), scale: (3, 3, 1)), material: Inline(emission: (0.2, 0.2, 0.2)))";
                let mut probe = probe(
                    gpu,
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, light, objects),
                    (64, 64),
                    0.0,
                )?;
                // The pearl quad covers the centre, the emissive one the border around it.
                let (centre, border) = (probe.pixel(32, 32), probe.pixel(2, 2));
                ensure(centre == [0.0; 3] && border == [0.2; 3], || {
                    format!("centre {centre:?} (0 wanted), border {border:?} (0.2 wanted)")
                })?;
                let only_those = probe
                    .pixels
                    .iter()
                    .all(|p| p[..3] == [0.0; 3] || p[..3] == [0.2; 3]);
                ensure(only_those, || {
                    "a pixel is neither 0 nor the emission".into()
                })?;
                Ok(format!(
                    "the lit quad exactly 0, the emissive one 0.2; {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "huge light intensity (1e6)",
            handling: "f32 arithmetic has headroom to 3e38; an 8-bit target clamps to white, a float target keeps the value",
            run: |gpu| {
                let light = "Point(position: (1, 1, 3), ambient: (1e6, 1e6, 1e6), diffuse: (1e6, 1e6, 1e6), specular: (1e6, 1e6, 1e6), marker: false)";
                let mut probe = probe(
                    gpu,
                    &[("q.obj", QUAD)],
                    &scene(CAMERA, light, &object("q.obj", "")),
                    (64, 64),
                    0.0,
                )?;
                ensure(probe.max_value() > 1e5, || {
                    format!("the brightest value is {:.3e}, not kept", probe.max_value())
                })?;
                Ok(format!(
                    "{}; {}",
                    probe.summary(),
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "zero scale",
            handling: "the model matrix is singular, so normals are undefined: the part is refused when its matrices are made and gets no uniform slot; the rest of the scene draws",
            run: |gpu| {
                let objects = format!(
                    "(name: \"flat\", obj: \"f.obj\", transform: (scale: (0, 0, 0))), {}",
                    object("q.obj", "transform: (translate: (0, 0, -1))")
                );
                let mut probe = probe(
                    gpu,
                    &[
                        ("q.obj", QUAD),
                        ("f.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\ng flat\nf 1 2 3\n"),
                    ],
                    &scene(CAMERA, LIGHT, &objects),
                    (64, 64),
                    0.0,
                )?;
                let flat = probe.part("flat").ok_or("no part 'flat'")?;
                singular_part_skipped(&mut probe, flat)?;
                ensure(probe.lit_pixels() > 0, || {
                    "the rest of the scene is not drawn".into()
                })?;
                Ok(format!("refused, no slot; {}", probe.against_reference()?))
            },
        },
        Case {
            name: "negative scale (mirror)",
            handling: "the normal matrix follows the geometry and the shader flips its front-face test where the determinant is negative",
            run: |gpu| {
                matches_reference(
                    gpu,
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
            run: |gpu| {
                matches_reference(
                    gpu,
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
            handling: "as zero scale: |det| over the column lengths below 1e-9 means refused, with no slot; seen from above, where the flattened cube would cover the middle, the quad below shows",
            run: |gpu| {
                let objects = "(name: \"box\", obj: \"c.obj\", transform: (scale: (1, 0, 1)), material: Inline(emission: (1, 0, 0))), \
                    (obj: \"q.obj\", transform: (translate: (0, -2, 0), rotate: (axis: (1, 0, 0), degrees: -90), scale: (3, 3, 1)), material: Inline(emission: (0, 0.5, 0)))";
                let mut probe = probe(
                    gpu,
                    &[("c.obj", CUBE), ("q.obj", QUAD)],
                    &scene(
                        "eye: (0, 4, 0), target: (0, 0, 0), up: (0, 0, -1)",
                        LIGHT,
                        objects,
                    ),
                    (64, 64),
                    0.0,
                )?;
                let flat = probe.part("c").ok_or("no part of the box")?;
                singular_part_skipped(&mut probe, flat)?;
                let centre = probe.pixel(32, 32);
                ensure(centre == [0.0, 0.5, 0.0], || {
                    format!("the middle is {centre:?}, not the quad below (0, 0.5, 0)")
                })?;
                Ok(format!(
                    "refused, no slot, the quad below shows; {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "NaN in a transform",
            handling: "refused when the scene is read, naming the field",
            run: |gpu| {
                refused(
                    gpu,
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
            run: |gpu| {
                refused(
                    gpu,
                    &[],
                    &scene("eye: (1, 1, 1), target: (1, 1, 1)", LIGHT, ""),
                    "camera.eye equals camera.target",
                )
            },
        },
        Case {
            name: "up parallel to the view direction",
            handling: "refused: the look-at basis is undefined (the interactive camera's pitch limit keeps it from happening while orbiting)",
            run: |gpu| {
                refused(
                    gpu,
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
            run: |gpu| {
                refused(
                    gpu,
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
            run: |gpu| {
                matches_reference(
                    gpu,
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
            handling: "exact exponential decay: dt = 0 leaves the view, a huge dt lands on the goal (5 wheel steps of 0.9 from distance 4), never past it",
            run: |_| {
                let view = ViewInfo {
                    fov_y_degrees: 45.0,
                    aspect: 1.0,
                    viewport_height_px: 600.0,
                    scene_bounds: None,
                };
                let mut camera =
                    CameraController::new(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, Vec3::Y);
                let start = camera.eye();
                let zoom = CameraInput {
                    zoom_steps: 5.0,
                    ..Default::default()
                };
                camera.update(&zoom, 0.0, &view);
                ensure(camera.eye() == start, || "dt = 0 moved the camera".into())?;
                camera.update(&CameraInput::default(), 10.0, &view);
                let goal = 4.0 * 0.9f64.powi(5);
                let distance = camera.eye().length();
                ensure(
                    camera.is_settled() && (distance - goal).abs() < 1e-12,
                    || format!("after 10 s the distance is {distance}, the goal {goal}"),
                )?;
                Ok(format!(
                    "dt 0: unmoved; dt 10 s: settled at exactly {goal:.6}"
                ))
            },
        },
        Case {
            name: "animation time 1e9 s",
            handling: "scene time is f64 and every curve wraps it by its period before anything becomes f32: the pose matches the closed form worked in integers, where an f32 clock would be off by most of a turn",
            run: |gpu| {
                let objects = object(
                    "c.obj",
                    "animations: [Orbit(center: (0, 0, 0), axis: (0, 1, 0), radius: 0.5, period: 7.3), Spin(axis: (1, 1, 0), period: 3.1)]",
                );
                let mut probe = probe(
                    gpu,
                    &[("c.obj", CUBE)],
                    &scene("eye: (3, 2, 6), target: (0, 0, 0)", LIGHT, &objects),
                    (64, 64),
                    1e9,
                )?;
                let seconds = 1_000_000_000;
                let orbit = exact::cycle_angle(seconds, 7.3);
                let start = DVec3::Y.any_orthonormal_vector() * 0.5;
                let expected_position = DQuat::from_axis_angle(DVec3::Y, orbit) * start;
                let spin = exact::cycle_angle(seconds, 3.1);
                let expected_rotation =
                    DQuat::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), spin);
                let mut cubes = probe.world.query_filtered::<&Transform, With<MeshId>>();
                let pose = *cubes.iter(&probe.world).next().ok_or("no cube")?;
                let position_error = (pose.translation - expected_position).length();
                let rotation_error = exact::angle_between(pose.rotation, expected_rotation);
                ensure(position_error < 1e-6 && rotation_error < 1e-6, || {
                    format!(
                        "at 1e9 s the cube is {position_error:e} from its place and {rotation_error:e} rad off its turn"
                    )
                })?;
                Ok(format!(
                    "pose within {position_error:.1e} and {rotation_error:.1e} rad of the integer closed form; {}",
                    probe.against_reference()?
                ))
            },
        },
        Case {
            name: "an empty scene",
            handling: "draws the background; no pipeline is even built",
            run: |gpu| {
                let probe = probe(gpu, &[], &scene(CAMERA, LIGHT, ""), (16, 16), 0.0)?;
                let pipelines = probe.world.resource::<PhongRenderer>().pipeline_count();
                ensure(probe.lit_pixels() == 0 && pipelines == 0, || {
                    format!(
                        "{} pixels lit, {pipelines} pipelines built",
                        probe.lit_pixels()
                    )
                })?;
                Ok("the background alone, no pipeline built".into())
            },
        },
        Case {
            name: "10,000 lights",
            handling: "refused, naming the limit: the shader's light array holds 16",
            run: |gpu| {
                let lights = vec!["Point(position: (0, 1, 0))"; 10_000].join(", ");
                refused(
                    gpu,
                    &[],
                    &format!("Scene(camera: ({CAMERA}), lights: [{lights}])"),
                    "10000 lights; at most 16",
                )
            },
        },
    ]
}
