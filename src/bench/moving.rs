//! The viewer's frames while the camera moves: drawn whole, and as the viewer draws them (small
//! and scaled up, at the divisor its [`Pacing`] settles on while whole frames take longer than
//! [`MOVING_FRAME_BUDGET`]), the camera orbiting its target a little every frame, the two kinds
//! taken in turns.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use glam::{DQuat, DVec3};

use super::{ms, percentile};
use crate::ecs::components::Camera;
use crate::render::preview::{self, MOVING_FRAME_BUDGET, Pacing};
use crate::render::{Gpu, RenderSettings, SceneRenderer};

/// For each scene (the built-in one when none is given), `frames` moving frames of each kind at
/// 800x600, 4x MSAA; p50s of recording to the GPU's end, and the divisor the viewer would draw
/// at.
pub fn moving_frame_cost(scenes: &[PathBuf], frames: usize) -> anyhow::Result<String> {
    let gpu = Gpu::headless()?;
    let settings = RenderSettings::sized(800, 600, 4);
    let scenes: Vec<PathBuf> = if scenes.is_empty() {
        vec![crate::assets::source::builtin_scene_path()]
    } else {
        scenes.to_vec()
    };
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
