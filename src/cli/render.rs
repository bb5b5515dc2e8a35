//! `phong render`: its arguments checked, the scene loaded and drawn frame by frame into the
//! output, with a progress bar for a sequence.

use super::args::RenderArgs;
use super::{Failure, bad_argument, check_scene_time, load_with, scene_path};
use crate::assets::AssetCache;
use crate::core::animation::{Animation, Spin};
use crate::core::terminal;
use crate::output::{self, Frames};
use crate::render::{Gpu, RenderSettings, SceneRenderer};

/// One moment, or a sequence of frames.
enum When {
    Still {
        time: f64,
    },
    Sequence {
        /// Without it, the turntable's one loop.
        frames: Option<output::FrameRange>,
        fps: f64,
        /// Seconds the camera takes to go once round its target.
        turntable: Option<f64>,
    },
}

impl When {
    fn of(args: &RenderArgs) -> Self {
        match (args.frames, args.turntable) {
            (None, None) => Self::Still { time: args.time },
            (frames, turntable) => Self::Sequence {
                frames,
                fps: args.fps,
                turntable: turntable.map(|t| t.0),
            },
        }
    }

    /// The frames asked for, refused where a number cannot work.
    fn frames(&self) -> Result<Frames, Failure> {
        match *self {
            Self::Still { time } => {
                check_scene_time("render", time)?;
                Ok(Frames::Still(time))
            }
            Self::Sequence { fps, .. } if !(fps.is_finite() && fps > 0.0) => Err(bad_argument(
                "render",
                format!("--fps {fps} must be a finite number of frames per second, above 0"),
            )),
            Self::Sequence {
                frames: Some(range),
                fps,
                ..
            } => Ok(Frames::AtRate { range, fps }),
            Self::Sequence {
                frames: None,
                fps,
                turntable,
            } => {
                let period = turntable.expect("a sequence without --frames is a turntable's");
                Frames::turntable_loop(period, fps).map_err(|e| bad_argument("render", e))
            }
        }
    }

    /// The GIF's playback rate.
    fn fps(&self) -> f64 {
        match *self {
            Self::Still { .. } => 1.0,
            Self::Sequence { fps, .. } => fps,
        }
    }

    fn turntable(&self) -> Option<f64> {
        match *self {
            Self::Still { .. } => None,
            Self::Sequence { turntable, .. } => turntable,
        }
    }
}

pub(super) fn render_command(args: RenderArgs, quiet: bool) -> Result<(), Failure> {
    let settings = RenderSettings {
        lighting: args.look.lighting(),
        ..args.frame.settings()
    };
    let when = When::of(&args);
    settings
        .validate()
        .map_err(|e| bad_argument("render", e.to_string()))?;
    let frames = when.frames()?;
    let sequence = !matches!(frames, Frames::Still(_));
    let turntable = when.turntable();
    let scene_path = scene_path(args.scene.as_deref());
    let output_path = args
        .output
        .unwrap_or_else(|| output::default_path(&scene_path, sequence, turntable.is_some()));
    let output =
        output::Output::parse(&output_path, sequence).map_err(|e| bad_argument("render", e))?;

    let overrides = args.look.overrides("render", &scene_path)?;
    let gpu = Gpu::headless().map_err(|e| Failure::Other(e.to_string()))?;
    let mut loaded = load_with(&scene_path, AssetCache::new(gpu.asset_limits()), &overrides)?;
    if let Some(period) = turntable {
        let camera = &mut loaded.desc.camera;
        if !(camera.animations.is_empty() && camera.target_animations.is_empty()) {
            return Err(bad_argument(
                "render",
                format!(
                    "--turntable takes a still camera round its target, and the camera of {} is animated already: render its own animation with --frames",
                    loaded.path.display()
                ),
            ));
        }
        let spin = Spin::turntable(camera.eye, camera.target, camera.up, period);
        camera.animations.push(Animation::Spin(spin));
    }
    let mut renderer = SceneRenderer::owning(gpu, loaded, args.look.aids(), settings)
        .map_err(|e| Failure::Other(e.to_string()))?;
    // A file that cannot be written is the user's path to fix: exit 2, as bad input.
    let unwritable = |e: String| bad_argument("render", e);
    let mut sink = output::FrameSink::open(output, when.fps()).map_err(unwritable)?;
    let progress = progress_bar(frames.count(), quiet || !sequence);
    for (frame, seconds) in frames.times() {
        let destination = sink.destination(frame).display().to_string();
        progress.set_message(terminal::visible(&destination).into_owned());
        renderer.set_time(seconds);
        let image = renderer
            .render()
            .map_err(|e| Failure::Other(e.to_string()))?;
        sink.add(frame, image).map_err(unwritable)?;
        progress.inc(1);
    }
    progress.finish_and_clear();
    let wrote = sink.finish().map_err(unwritable)?;
    terminal::print(&format!(
        "wrote {wrote}, {}x{}",
        settings.width, settings.height
    ));
    Ok(())
}

/// A progress bar with an ETA on stderr; none when quiet or when stderr is not a terminal.
fn progress_bar(frames: u64, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(frames);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} frames, {per_sec}, {eta} left: {msg}",
        )
        .expect("the template is valid"),
    );
    bar
}
