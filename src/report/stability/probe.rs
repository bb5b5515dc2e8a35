//! The harness every case runs on: a scene written in memory, loaded as a file would be,
//! rendered into a 32-bit float target, checked finite pixel by pixel and component by
//! component, and held to the f64 reference.

use std::path::Path;

use bevy_ecs::prelude::*;

use crate::assets::{self, AssetCache, Limits};
use crate::core::error::Problems;
use crate::core::transform::Transform;
use crate::ecs::components::{Camera, Light, MeshId, WorldMatrices};
use crate::reference::{ReferenceImage, ReferenceSettings, render_reference};
use crate::render::{Gpu, SceneRenderer};
use crate::report::{ErrorStats, db};

/// The masked PSNR every render must reach against the f64 reference.
const REFERENCE_DB: f64 = 50.0;

pub(super) const QUAD: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";
pub(super) const CUBE: &str = "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\nv -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n\
f 1 2 3 4\nf 6 5 8 7\nf 2 6 7 3\nf 5 1 4 8\nf 4 3 7 8\nf 5 6 2 1\n";

/// A scene of objects on a black background, with one light.
pub(super) fn scene(camera: &str, light: &str, objects: &str) -> String {
    format!(
        "Scene(camera: ({camera}), background: (0, 0, 0), lights: [{light}], objects: [{objects}])"
    )
}

pub(super) const CAMERA: &str = "eye: (0, 0, 4), target: (0, 0, 0)";
pub(super) const LIGHT: &str = "Point(position: (1, 1, 3), marker: false)";

pub(super) fn object(obj: &str, extra: &str) -> String {
    format!("(obj: \"{obj}\", material: Preset(\"pearl\"), {extra})")
}

/// Where the case's files seem to be; they are read from memory.
const FOLDER: &str = "case";

/// What a probe render found.
pub(super) struct Probe {
    width: u32,
    height: u32,
    /// Linear, unclamped.
    pub(super) pixels: Vec<[f32; 4]>,
    pub(super) world: World,
    warnings: Vec<String>,
}

impl Probe {
    pub(super) fn lit_pixels(&self) -> usize {
        self.pixels
            .iter()
            .filter(|p| p[..3].iter().any(|c| *c != 0.0))
            .count()
    }

    pub(super) fn max_value(&self) -> f32 {
        self.pixels
            .iter()
            .flat_map(|p| p[..3].iter().copied())
            .fold(0.0, f32::max)
    }

    pub(super) fn summary(&self) -> String {
        format!(
            "{} of {} pixels lit, brightest {:.3e}",
            self.lit_pixels(),
            self.pixels.len(),
            self.max_value()
        )
    }

    /// The render against the f64 reference of the same World, off silhouettes, with both
    /// clamped to 0..=1 as an 8-bit target would: at least [`REFERENCE_DB`].
    pub(super) fn against_reference(&mut self) -> Result<String, String> {
        self.against_reference_at(1, REFERENCE_DB)
    }

    /// Like [`Self::against_reference`], the reference taking N×N samples a pixel, and at least
    /// `min_db` from it.
    pub(super) fn against_reference_at(
        &mut self,
        samples_per_axis: u32,
        min_db: f64,
    ) -> Result<String, String> {
        let truth = self.reference(samples_per_axis);
        let clamped: Vec<[f64; 3]> = self
            .pixels
            .iter()
            .map(|p| [0, 1, 2].map(|c| f64::from(p[c]).clamp(0.0, 1.0)))
            .collect();
        let stats = ErrorStats::between(&clamped, &truth, |i| !truth.edges[i]);
        if stats.psnr_db >= min_db {
            Ok(format!(
                "{} dB from the f64 reference off silhouettes",
                db(stats.psnr_db)
            ))
        } else {
            Err(format!(
                "{} dB from the f64 reference off silhouettes (at least {min_db} needed), worst {:.4}",
                db(stats.psnr_db),
                stats.max_abs
            ))
        }
    }

    /// The f64 reference of the probe's World, N×N samples a pixel.
    pub(super) fn reference(&mut self, samples_per_axis: u32) -> ReferenceImage {
        render_reference(
            &mut self.world,
            ReferenceSettings {
                width: self.width,
                height: self.height,
                samples_per_axis,
            },
        )
    }

    /// The entity of the part named `name`.
    pub(super) fn part(&mut self, name: &str) -> Option<Entity> {
        let mut parts = self.world.query::<(Entity, &Name, &MeshId)>();
        parts
            .iter(&self.world)
            .find(|(_, n, _)| n.as_str() == name)
            .map(|(e, _, _)| e)
    }

    pub(super) fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        let p = self.pixels[(y * self.width + x) as usize];
        [p[0], p[1], p[2]]
    }
}

/// Loads a scene from memory and renders it at `seconds` of scene time, checking that every
/// pixel and every component is finite.
pub(super) fn probe(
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
            && !(m.linear.is_finite() && m.translation.is_finite())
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
pub(super) fn matches_reference(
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
pub(super) fn refused(
    gpu: &Gpu,
    files: &[(&str, &str)],
    scene: &str,
    needle: &str,
) -> Result<String, String> {
    match probe(gpu, files, scene, (8, 8), 0.0) {
        Err(message) if message.starts_with("refused: ") && message.contains(needle) => Ok(message),
        Err(message) => Err(format!("wrong failure: {message}")),
        Ok(probe) => Err(format!("accepted: {}", probe.summary())),
    }
}

/// Fails with `message` unless `ok`.
pub(super) fn ensure(ok: bool, message: impl FnOnce() -> String) -> Result<(), String> {
    if ok { Ok(()) } else { Err(message()) }
}

/// How many lines the probe's warnings holding `text` speak of: a warning said of many lines
/// is one summary, `… (N such lines; first at lines …)`.
pub(super) fn warnings_with(probe: &Probe, text: &str) -> usize {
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
