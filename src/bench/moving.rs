//! The viewer's frames while the camera moves: drawn whole, and as the viewer draws them (small
//! and scaled up, at the divisor its [`Pacing`] settles on while whole frames take longer than
//! [`MOVING_FRAME_BUDGET`]), the camera orbiting its target a little every frame, the two kinds
//! taken in turns. And what shadows cost while the camera goes round a still scene: its
//! frames with every light casting shadows against the same frames with none.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use glam::{DQuat, DVec3};

use super::{ms, percentile};
use crate::assets::LoadedScene;
use crate::ecs::components::Camera;
use crate::render::preview::{self, MOVING_FRAME_BUDGET, Pacing};
use crate::render::{Gpu, PhongRenderer, RenderSettings, SceneRenderer};
use crate::scene::LightDesc;

/// For each scene (the built-in one when none is given), `frames` moving frames of each kind at
/// 800x600, 4x MSAA; p50s of recording to the GPU's end, and the divisor the viewer would draw
/// at.
pub fn moving_frame_cost(scenes: &[PathBuf], frames: usize) -> anyhow::Result<String> {
    let (gpu, settings, scenes) = set_up(scenes)?;
    let mut out = format!(
        "moving frames: 800x600 4x MSAA on {}, p50 of {frames} frames each, the camera orbiting\n\
         whole = the frame as drawn still; moving = as the viewer draws it while the camera moves:\n\
         1/divisor a side and scaled up, the divisor its pacing settles on against a {:.0} ms budget\n\n\
         | scene | whole ms | divisor | moving ms | moving / whole |\n\
         | --- | ---: | ---: | ---: | ---: |\n",
        gpu.describe(),
        MOVING_FRAME_BUDGET * 1e3,
    );
    for path in &scenes {
        let scene = crate::assets::load_scene(path).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut renderer = SceneRenderer::new(gpu.clone(), &scene, settings)?;
        // Pipelines and uploads out of the way.
        renderer.draw_and_wait()?;
        // The viewer's pacing, fed frames drawn back to back until its divisor settles.
        let mut pacing = Pacing::default();
        for _ in 0..2 * preview::MAX_DIVISOR {
            orbit(&mut renderer);
            draw(&mut renderer, pacing.divisor())?;
            pacing.presented(pacing.divisor(), true, Instant::now());
        }
        let divisor = pacing.divisor();
        let (mut whole, mut moving) = (Vec::new(), Vec::new());
        for _ in 0..frames.max(1) {
            orbit(&mut renderer);
            whole.push(ms(renderer.draw_and_wait()?.wall));
            orbit(&mut renderer);
            moving.push(draw(&mut renderer, divisor)?);
        }
        let (whole, moving) = (percentile(&whole, 50.0), percentile(&moving, 50.0));
        let _ = writeln!(
            out,
            "| {} | {whole:.1} | {divisor} | {moving:.1} | {:.2} |",
            path.display(),
            moving / whole
        );
    }
    Ok(out)
}

/// For each scene (the built-in one when none is given), `frames` frames of the camera going
/// round it at 800x600, 4x MSAA, drawn with every light but headlights casting shadows and with
/// none, in turns: p50s, their ratio, and the shadow layers drawn a frame, which a still scene
/// draws once and keeps.
pub fn orbit_shadow_cost(scenes: &[PathBuf], frames: usize) -> anyhow::Result<String> {
    let (gpu, settings, scenes) = set_up(scenes)?;
    let mut out = format!(
        "orbiting shadows: 800x600 4x MSAA on {}, p50 of {frames} frames each, the camera orbiting\n\
         shadowed = every light but headlights casting shadows; unshadowed = none; layers = shadow\n\
         layers drawn a frame while orbiting (a still scene draws them once, before the timing)\n\n\
         | scene | shadowed ms | unshadowed ms | shadowed / unshadowed | layers a frame |\n\
         | --- | ---: | ---: | ---: | ---: |\n",
        gpu.describe(),
    );
    for path in &scenes {
        let scene = crate::assets::load_scene(path).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut shadowed = SceneRenderer::new(gpu.clone(), &casting(&scene, true), settings)?;
        let mut unshadowed = SceneRenderer::new(gpu.clone(), &casting(&scene, false), settings)?;
        // Pipelines, uploads and the first shadow layers out of the way.
        shadowed.draw_and_wait()?;
        unshadowed.draw_and_wait()?;
        let layers_before = layers_drawn(&shadowed);
        let (mut with, mut without) = (Vec::new(), Vec::new());
        for _ in 0..frames.max(1) {
            orbit(&mut shadowed);
            with.push(ms(shadowed.draw_and_wait()?.wall));
            orbit(&mut unshadowed);
            without.push(ms(unshadowed.draw_and_wait()?.wall));
        }
        let layers = (layers_drawn(&shadowed) - layers_before) as f64 / with.len() as f64;
        let (with, without) = (percentile(&with, 50.0), percentile(&without, 50.0));
        let _ = writeln!(
            out,
            "| {} | {with:.1} | {without:.1} | {:.2} | {layers:.1} |",
            path.display(),
            with / without
        );
    }
    Ok(out)
}

/// `scene` with every light that can cast shadows casting them, or none.
fn casting(scene: &LoadedScene, shadows: bool) -> LoadedScene {
    let mut scene = scene.clone();
    for light in &mut scene.desc.lights {
        match light {
            LightDesc::Point(light) => light.shadows = shadows,
            LightDesc::Directional(light) => light.shadows = shadows,
            LightDesc::Spot(light) => light.shadows = shadows,
            LightDesc::Headlight(_) => {}
        }
    }
    scene
}

fn layers_drawn(renderer: &SceneRenderer) -> u64 {
    renderer
        .world
        .resource::<PhongRenderer>()
        .shadow_layers_drawn()
}

/// What both benchmarks draw with: the headless device, 800x600 at 4x MSAA, and the scenes
/// asked for (the built-in one when none is).
fn set_up(scenes: &[PathBuf]) -> anyhow::Result<(Gpu, RenderSettings, Vec<PathBuf>)> {
    let scenes = if scenes.is_empty() {
        vec![crate::assets::source::builtin_scene_path()]
    } else {
        scenes.to_vec()
    };
    Ok((Gpu::headless()?, RenderSettings::sized(800, 600, 4), scenes))
}

/// One frame drawn `divisor` times smaller (whole at 1), waited for: its milliseconds.
fn draw(renderer: &mut SceneRenderer, divisor: u32) -> anyhow::Result<f64> {
    let timing = if divisor > 1 {
        renderer.preview_and_wait(divisor)?
    } else {
        renderer.draw_and_wait()?
    };
    Ok(ms(timing.wall))
}

/// Turns the camera 2° about its target, round its up axis.
fn orbit(renderer: &mut SceneRenderer) {
    let mut cameras = renderer.world.query::<&mut Camera>();
    for mut camera in cameras.iter_mut(&mut renderer.world) {
        let turn = DQuat::from_axis_angle(camera.up.as_dvec3().normalize(), 2f64.to_radians());
        let offset: DVec3 = camera.eye - camera.target;
        camera.eye = camera.target + turn * offset;
    }
}
