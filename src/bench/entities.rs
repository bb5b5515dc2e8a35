//! Many entities: the many-cubes scene at growing counts, loaded, drawn once, then drawn frame
//! after frame, still or with every entity animated.

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use super::{ms, peak_rss_mb, percentile, reset_peak_rss};
use crate::ecs::components::ViewAids;
use crate::render::scene_renderer::release_freed_memory;
use crate::render::{Gpu, PhongRenderer, RenderSettings, SceneRenderer};

/// What one count measured.
struct Row {
    count: usize,
    triangles: usize,
    /// In the last frame's main pass.
    draw_calls: usize,
    load: Duration,
    first_frame: Duration,
    cpu_ms: f64,
    wall_ms: f64,
    baseline_ms: Option<f64>,
    peak_mb: Option<f64>,
}

/// For each count: the scene file's load (what `phong check` does), the first frame (the World,
/// the uploads, the pipelines, the pixels read back), then `frames` frames, each timed on the
/// CPU (systems, uploads, recording, submit) and to the GPU's end. The baseline is the same
/// triangles drawn by the one-draw path (see `frame`), so wall / one-draw is what the
/// entities cost beyond their pixels. Peak memory is the process's from the load to the last
/// engine frame, the baseline's own copy of the triangles and what earlier counts freed left
/// out.
pub fn entities(counts: &[usize], animated: bool, frames: usize) -> anyhow::Result<String> {
    let gpu = Gpu::headless()?;
    let settings = RenderSettings::sized(800, 600, 4);
    let mut rows = Vec::new();
    for &count in counts {
        let dir = tempfile::tempdir()?;
        let path = super::write_many_cubes(dir.path(), count, animated)?;
        reset_peak_rss();
        let started = Instant::now();
        let scene = crate::assets::load_scene(&path).map_err(|e| anyhow::anyhow!("{e}"))?;
        let load = started.elapsed();
        let triangles = scene.triangle_count();
        let started = Instant::now();
        // As `phong render` does: the loaded scene goes once the World holds it.
        let mut renderer =
            SceneRenderer::owning(gpu.clone(), scene, ViewAids::default(), settings)?;
        renderer.render()?;
        let first_frame = started.elapsed();
        let (mut cpu, mut wall) = (Vec::new(), Vec::new());
        for frame in 1..=frames {
            renderer.set_time(frame as f64 / 60.0);
            let timing = renderer.draw_and_wait()?;
            cpu.push(ms(timing.cpu));
            wall.push(ms(timing.wall));
        }
        // The engine's peak: the baseline's merged mesh is not the engine's to carry.
        let peak_mb = peak_rss_mb();
        let draw_calls = renderer.world.resource::<PhongRenderer>().draw_calls();
        let baseline_ms = super::frame::one_draw_frame_ms(&mut renderer, frames)?;
        // What this count freed goes back to the system, so the next count's peak is its own.
        drop(renderer);
        release_freed_memory();
        rows.push(Row {
            count,
            triangles,
            draw_calls,
            load,
            first_frame,
            cpu_ms: percentile(&cpu, 50.0),
            wall_ms: percentile(&wall, 50.0),
            baseline_ms,
            peak_mb,
        });
    }
    let mut out = format!(
        "entities: the many-cubes grid, {}, 800x600 4x MSAA on {}; frame figures are p50 of {frames}\n\
         frame CPU = systems + uploads + recording + submit; frame wall adds the wait for the GPU;\n\
         one-draw = the same triangles in one buffer, one draw, no ECS (the baseline)\n\n\
         | entities | triangles | draw calls | load ms | first frame ms | frame CPU ms | CPU ns / entity | frame wall ms | one-draw wall ms | wall / one-draw | peak RSS MB |\n\
         | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        if animated {
            "every entity animated"
        } else {
            "still"
        },
        gpu.describe()
    );
    for row in rows {
        let optional = |value: Option<f64>, digits: usize| {
            value.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.0} | {:.1} | {} | {} | {} |",
            row.count,
            row.triangles,
            row.draw_calls,
            ms(row.load),
            ms(row.first_frame),
            row.cpu_ms,
            row.cpu_ms * 1e6 / row.count.max(1) as f64,
            row.wall_ms,
            optional(row.baseline_ms, 1),
            optional(row.baseline_ms.map(|b| row.wall_ms / b), 2),
            optional(row.peak_mb, 0),
        );
    }
    Ok(out)
}
