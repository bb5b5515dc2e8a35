//! The `phong` command line: argument parsing and one small function per subcommand.
//!
//! Owns what the user types and what is printed back, and the exit codes: 0 success, 2 bad
//! input (a scene or asset problem, bad arguments, or an output path that cannot be written),
//! 1 anything else (no graphics device, a device error). The work itself lives in the library
//! modules.

mod signals;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bevy_ecs::prelude::*;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::assets::source;
use crate::assets::{self, AssetCache, Limits, LoadedScene, Reading};
use crate::core::color::ColorMode;
use crate::core::error::{DIAGNOSTICS, Problems, Severity};
use crate::core::material;
use crate::core::terminal;
use crate::ecs::components::{MeshId, PartOf, Surface, ViewAids};
use crate::output;
use crate::render::{self, Gpu, RenderSettings};
use crate::scene::LightDesc;

#[derive(Parser, Debug)]
#[command(
    name = "phong",
    version,
    about = "A Phong scene engine: RON scenes of OBJ parts, drawn with wgpu"
)]
pub struct Cli {
    /// Without a command, phong opens the built-in Cornell box in a window.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Print no warnings, only errors.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Say more: -v what phong does, -vv its details. The graphics libraries' own logs stay at
    /// warnings unless RUST_LOG asks for them.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

impl Cli {
    /// Logs go to stderr, each line `TARGET: LEVEL: message`; diagnostics about input files
    /// are printed as they are (`FILE:LINE:COL: warning: message`). RUST_LOG, when set, decides
    /// what is shown, except that `-q` and `-v` have the last word on phong's own lines.
    pub fn init_logging(&self) {
        let base = std::env::var("RUST_LOG").unwrap_or_else(|_| "warn".to_string());
        let filter = match (self.quiet, self.verbose) {
            (true, _) => "error".to_string(),
            (false, 0) => base,
            (false, 1) => format!("{base},phong=info"),
            (false, _) => format!("{base},phong=debug"),
        };
        env_logger::Builder::new()
            .parse_filters(&filter)
            .format(|out, record| {
                let message = record.args().to_string();
                let message = terminal::visible(&message);
                if record.target() == crate::core::error::DIAGNOSTICS {
                    return writeln!(out, "{message}");
                }
                let level = match record.level() {
                    log::Level::Warn => "warning".to_string(),
                    other => other.as_str().to_lowercase(),
                };
                let source = record.target().split("::").next().unwrap_or("phong");
                writeln!(out, "{source}: {level}: {message}")
            })
            .init();
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene to a PNG or JPEG, or a sequence of frames to numbered images or an
    /// animated GIF (the built-in Cornell box when no scene is given).
    // A negative --time or --fps then reaches its own message, not clap's advice to write `-- -1`
    // (which would make it the scene).
    #[command(allow_negative_numbers = true)]
    Render {
        /// The scene file (RON) or a bare model (OBJ) [default: the built-in Cornell box].
        scene: Option<PathBuf>,
        /// Where to write: NAME.png or NAME.jpg; with --frames, a pattern such as
        /// 'out/frame_{frame:04}.png' or NAME.gif [default: the scene's stem + .png, or
        /// + _{frame:04}.png for a sequence, in the current folder].
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        frame: FrameArgs,
        /// The scene time to render, in seconds: the same moment the viewer shows at that time.
        #[arg(long, default_value_t = 0.0, conflicts_with = "frames")]
        time: f64,
        /// Render a sequence: frames A..B (B not included), A..=B, or N (0..N); frame k shows
        /// scene time k / fps, exactly what --time k/fps shows.
        #[arg(long, value_name = "RANGE", allow_hyphen_values = true)]
        frames: Option<output::FrameRange>,
        /// Frames per second of scene time in a sequence, and the GIF's playback rate.
        #[arg(long, default_value_t = 30.0)]
        fps: f64,
        /// Take the camera once around its target in this time (`4s`, `4`), as a sequence of
        /// one loop [default output: the scene's stem + _turntable.gif].
        #[arg(
            long,
            value_name = "SECONDS",
            conflicts_with = "time",
            allow_hyphen_values = true
        )]
        turntable: Option<output::Seconds>,
        #[command(flatten)]
        look: LookArgs,
    },
    /// Open a scene in a window (the built-in Cornell box when no scene is given), with an
    /// orbit camera, animation, and hot reload of the scene file and its assets.
    #[command(
        after_help = format!("Controls: {}", crate::viewer::CONTROLS),
        allow_negative_numbers = true
    )]
    View {
        /// The scene file (RON) or a bare model (OBJ) [default: the built-in Cornell box].
        scene: Option<PathBuf>,
        #[command(flatten)]
        frame: FrameArgs,
        #[command(flatten)]
        look: LookArgs,
        /// The scene time to start at, in seconds.
        #[arg(long, default_value_t = 0.0)]
        time: f64,
        /// Render this many frames, frame k at scene time --time + k/60 s, then exit: a scene
        /// that does not load exits 2.
        #[arg(long, value_name = "N", value_parser = frame_count)]
        frames: Option<u32>,
        /// With --frames, save the last frame to this PNG or JPEG.
        #[arg(long, requires = "frames")]
        screenshot: Option<PathBuf>,
        /// Screenshots (P, --screenshot) are drawn again offscreen at this many times the
        /// window's width and height, 1 to 8: a 4K image from a small window.
        #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=8))]
        screenshot_scale: u32,
        /// While the camera moves, frames slower than this many milliseconds are drawn at a
        /// lower resolution (down to a quarter a side) and scaled up; the frame after it stops
        /// is whole. 0: always whole.
        #[arg(long, value_name = "MS", default_value_t = 50.0)]
        moving_budget: f64,
    },
    /// Print one line per entity (name, triangles, material and where it came from) and the
    /// lights.
    Inspect {
        /// The scene file (RON) or a bare model (OBJ) [default: the built-in Cornell box].
        scene: Option<PathBuf>,
    },
    /// Load everything a scene names and print every problem and warning; exit 0 when it
    /// loads, 2 when not.
    Check {
        /// The scene file (RON) or a bare model (OBJ) [default: the built-in Cornell box].
        scene: Option<PathBuf>,
        /// Make every warning an error (exit 2): for scripts and CI that want a scene to load
        /// with nothing put in place of what it names.
        #[arg(long)]
        strict: bool,
    },
    /// Write the scene a bare model opens in as an editable, commented RON file.
    Init {
        /// The model (OBJ).
        model: PathBuf,
        /// Where to write the scene [default: the model's stem + .ron, in the current folder].
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Replace the file if it exists.
        #[arg(long)]
        force: bool,
        /// Which axis of the model points up: +x, -x, +y, -y, +z or -z [default: +y].
        #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
        up: Option<assets::model::UpAxis>,
    },
    /// Print the 24 material presets.
    Materials,
    /// Measure error against run time (GPU ladder against the f64 reference), drift against
    /// run time and camera smoothing; write them as Markdown, CSV and an SVG plot.
    Report {
        /// The scene to measure (RON) or a bare model (OBJ) [default: the built-in Cornell box].
        scene: Option<PathBuf>,
        /// Where to write report.md, ladder.csv, error_vs_time.svg and flip_worst.png.
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Small sizes and few frames: seconds instead of minutes.
        #[arg(long)]
        quick: bool,
        /// Run the stability suite instead, on its own built-in cases, printing one row per
        /// case; exit 1 if any fails.
        #[arg(long, conflicts_with_all = ["scene", "out", "quick"])]
        stability: bool,
    },
    /// Measure and print a table, each figure next to a baseline taken in the same run.
    Bench {
        /// A few seconds' worth of each measurement, whatever the sizes asked: CI's smoke run.
        #[arg(long, global = true)]
        quick: bool,
        #[command(subcommand)]
        what: BenchCommand,
    },
}

/// What `phong bench` measures.
#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Reload latency: file edit → change applied → frame drawn, p50 and p95.
    Reload {
        /// The OBJ to load (its folder's files are copied to a temp folder) [default: the
        /// built-in Cornell box].
        #[arg(long)]
        obj: Option<PathBuf>,
        /// Edits of each kind, 1 to 10,000.
        #[arg(long, default_value_t = 20, value_parser = bounded(1, 10_000))]
        edits: usize,
    },
    /// OBJ reading: the engine's whole OBJ path against bare tobj plus the same vertex build,
    /// on each file and on a generated OBJ.
    Load {
        /// OBJ files to read besides the generated one.
        files: Vec<PathBuf>,
        /// Triangles in the generated OBJ, at least (a square grid of quads with texture
        /// coordinates and normals), 1 to 20,000,000 (a 1.2 GB OBJ).
        #[arg(long, default_value_t = 2_000_000, value_parser = bounded(1, 20_000_000))]
        triangles: usize,
    },
    /// Many entities: the many-cubes grid (a cube and an octahedron in four presets) at each
    /// count: load, first frame, per-frame CPU and GPU time against a one-draw baseline.
    Entities {
        /// Entity counts, comma-separated, each 1 to 2,000,000.
        #[arg(
            long,
            value_delimiter = ',',
            default_values_t = [1, 1_000, 10_000, 100_000],
            value_parser = bounded(1, 2_000_000)
        )]
        counts: Vec<usize>,
        /// Every entity spins, so every slot changes every frame.
        #[arg(long)]
        animated: bool,
        /// Frames timed at each count, 1 to 100,000.
        #[arg(long, default_value_t = 30, value_parser = bounded(1, 100_000))]
        frames: usize,
    },
    /// Frame cost: the engine's frame against one draw of the same triangles with the same
    /// shader, camera and lights, no ECS.
    Frame {
        /// Scenes or OBJ models [default: the built-in Cornell box].
        scenes: Vec<PathBuf>,
        /// Frames timed for each, 1 to 100,000.
        #[arg(long, default_value_t = 30, value_parser = bounded(1, 100_000))]
        frames: usize,
        /// Also a generated OBJ of this many cubes, each a part with a mesh of its own (0: none),
        /// at most 1,000,000.
        #[arg(long, default_value_t = 0, value_parser = bounded(0, 1_000_000))]
        parts: usize,
        /// Instead: the viewer's frames while the camera moves, drawn whole and drawn small and
        /// scaled up (as the viewer does when whole frames are slow), the camera orbiting.
        #[arg(long, conflicts_with = "parts")]
        interactive: bool,
    },
}

/// Runs one benchmark and prints its table; `quick` shrinks it to a smoke run.
fn bench_command(what: BenchCommand, quick: bool) -> Result<(), Failure> {
    let named: Vec<&Path> = match &what {
        BenchCommand::Reload { obj, .. } => obj.iter().map(PathBuf::as_path).collect(),
        BenchCommand::Load { files, .. } => files.iter().map(PathBuf::as_path).collect(),
        BenchCommand::Frame { scenes, .. } => scenes.iter().map(PathBuf::as_path).collect(),
        BenchCommand::Entities { .. } => Vec::new(),
    };
    check_bench_inputs(&named)?;
    let table = match what {
        BenchCommand::Reload { obj, edits } => {
            crate::bench::reload_latency(obj.as_deref(), if quick { 2 } else { edits })
        }
        BenchCommand::Load { files, triangles } => {
            crate::bench::obj_loading(&files, if quick { 20_000 } else { triangles })
        }
        BenchCommand::Entities {
            counts,
            animated,
            frames,
        } => {
            let (counts, frames) = if quick {
                (vec![1, 1_000], 3)
            } else {
                (counts, frames)
            };
            crate::bench::entities(&counts, animated, frames)
        }
        BenchCommand::Frame {
            scenes,
            frames,
            parts,
            interactive,
        } => {
            let (frames, parts) = if quick {
                (3, parts.min(500))
            } else {
                (frames, parts)
            };
            if interactive {
                crate::bench::moving_frame_cost(&scenes, frames)
            } else {
                crate::bench::frame_cost(&scenes, parts, frames)
            }
        }
    };
    table
        .map(|table| terminal::print_text(&table))
        .map_err(|e| Failure::Other(e.to_string()))
}

/// `view --frames`: a count, where `render --frames` takes a range.
fn frame_count(text: &str) -> Result<u32, String> {
    text.parse().map_err(|_| {
        format!("{text:?} is not a number of frames: view draws N frames (render takes ranges such as 0..30)")
    })
}

/// The files a benchmark reads, loaded once before seconds of measuring: one that does not load
/// is the user's to mend, said as every command says it (exit 2).
fn check_bench_inputs(paths: &[&Path]) -> Result<(), Failure> {
    for path in paths {
        load_without_drawing(path, &Default::default())?;
    }
    Ok(())
}

/// A size a benchmark allocates for, bounded before anything is: `min` to `max`.
fn bounded(min: usize, max: usize) -> impl Fn(&str) -> Result<usize, String> + Clone {
    move |text| {
        text.parse()
            .ok()
            .filter(|n| (min..=max).contains(n))
            .ok_or_else(|| format!("a whole number from {min} to {max} is needed"))
    }
}

/// How the scene is shaded, shared by `render` and `view`.
#[derive(Args, Clone, Copy, Debug)]
pub struct LookArgs {
    /// Override the scene's colour pipeline.
    #[arg(long, value_enum)]
    pub color: Option<ColorArg>,
    /// Where the Phong terms are evaluated.
    #[arg(long, value_enum, default_value_t = LightingArg::PerFragment)]
    pub lighting: LightingArg,
    /// Override the scene's background: R,G,B, each 0 to 1 as the scene file writes colours
    /// (`0.2,0.2,0.25`).
    #[arg(long, value_name = "R,G,B", value_parser = rgb)]
    pub background: Option<[f32; 3]>,
    /// Which axis of a bare model points up: +x, -x, +y, -y, +z or -z (F3D's --up) [default:
    /// +y]. A scene file's camera says its own up.
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub up: Option<assets::model::UpAxis>,
    /// Draw a ground grid under the scene, with the x, y and z directions (red, green, blue)
    /// from its centre (G in the viewer).
    #[arg(long)]
    pub grid: bool,
    /// Draw every triangle's edges over the scene (M in the viewer).
    #[arg(long)]
    pub edges: bool,
    /// Make every warning an error: a scene that loads only by putting a default in place of
    /// something it names (a missing MTL file or texture) does not load (exit 2).
    #[arg(long)]
    pub strict: bool,
}

/// `R,G,B` as three numbers.
fn rgb(text: &str) -> Result<[f32; 3], String> {
    let values: Vec<f32> = text
        .split(',')
        .map(|v| v.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{text:?} is not three numbers R,G,B: {e}"))?;
    match values[..] {
        [r, g, b] if values.iter().all(|v| v.is_finite() && *v >= 0.0) => Ok([r, g, b]),
        [_, _, _] => Err(format!(
            "{text:?}: each of R,G,B must be a finite number, 0 or more"
        )),
        _ => Err(format!("{text:?} is not three numbers R,G,B")),
    }
}

impl LookArgs {
    fn color_mode(&self) -> Option<ColorMode> {
        self.color.map(|color| match color {
            ColorArg::Direct => ColorMode::Direct,
            ColorArg::Srgb => ColorMode::Srgb,
        })
    }

    /// What these arguments ask over the scene `scene` says; `--up` only for a bare model.
    fn overrides(&self, command: &str, scene: &Path) -> Result<assets::Overrides, Failure> {
        if self.up.is_some() && !assets::model::is_model(scene) {
            return Err(bad_argument(
                command,
                format!(
                    "--up stands a bare model (.obj) up; {} is a scene, whose camera says its own up",
                    scene.display()
                ),
            ));
        }
        Ok(assets::Overrides {
            color: self.color_mode(),
            background: self.background,
            up: self.up.unwrap_or_default(),
            strict: self.strict,
        })
    }

    fn aids(&self) -> ViewAids {
        ViewAids {
            grid: self.grid,
            edges: self.edges,
        }
    }

    fn lighting(&self) -> render::Lighting {
        match self.lighting {
            LightingArg::PerFragment => render::Lighting::PerFragment,
            LightingArg::PerVertex => render::Lighting::PerVertex,
        }
    }
}

/// Image size and antialiasing, shared by `render` and `view`.
#[derive(Args, Clone, Copy, Debug)]
pub struct FrameArgs {
    /// Width of the image (or window), in pixels.
    #[arg(long, default_value_t = 800)]
    pub width: u32,
    /// Height of the image (or window), in pixels.
    #[arg(long, default_value_t = 600)]
    pub height: u32,
    /// Samples per pixel: 1 or 4.
    #[arg(long, default_value_t = 4)]
    pub msaa: u32,
}

impl FrameArgs {
    fn settings(&self) -> RenderSettings {
        RenderSettings::sized(self.width, self.height, self.msaa)
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum LightingArg {
    /// Per fragment, as the original program.
    PerFragment,
    /// Per vertex (Gouraud): lit at the vertices, interpolated.
    PerVertex,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ColorArg {
    /// Lit values straight to 8 bits, as the original program.
    Direct,
    /// sRGB textures decoded, output encoded.
    Srgb,
}

/// Why a command failed, which decides the exit code.
enum Failure {
    Input(Problems),
    Other(String),
}

impl From<Problems> for Failure {
    fn from(p: Problems) -> Self {
        Self::Input(p)
    }
}

/// What clap says of arguments it could not take (or of `--help` and `--version`), printed as
/// every other line is: an argument quoted back may hold any byte.
pub fn refused(refusal: &clap::Error) -> ExitCode {
    // Plain text: clap's colours would be escaped as any other control character.
    let text = refusal.render().to_string();
    if refusal.use_stderr() {
        terminal::eprint_each(text.lines());
    } else {
        terminal::print_text(&text);
    }
    ExitCode::from(u8::try_from(refusal.exit_code()).unwrap_or(2))
}

pub fn run(cli: Cli) -> ExitCode {
    signals::remove_unfinished_files_on_stop();
    // No command is `phong view`, with its defaults.
    let command = cli.command.unwrap_or_else(|| {
        Cli::parse_from(["phong", "view"])
            .command
            .expect("`phong view` parses")
    });
    let result = match command {
        Command::View {
            scene,
            frame,
            look,
            time,
            frames,
            screenshot,
            screenshot_scale,
            moving_budget,
        } => {
            let scene = scene_path(scene.as_deref());
            look.overrides("view", &scene).and_then(|overrides| {
                view_command(crate::viewer::ViewOptions {
                    scene,
                    size: (frame.width, frame.height),
                    msaa: frame.msaa,
                    frames,
                    screenshot,
                    screenshot_scale,
                    moving_budget_seconds: moving_budget / 1e3,
                    overrides,
                    aids: look.aids(),
                    lighting: look.lighting(),
                    start_time: time,
                })
            })
        }
        Command::Render {
            scene,
            output,
            frame,
            time,
            frames,
            fps,
            turntable,
            look,
        } => render_command(RenderJob {
            scene,
            output,
            settings: RenderSettings {
                lighting: look.lighting(),
                ..frame.settings()
            },
            when: match (frames, turntable) {
                (None, None) => When::Still { time },
                (frames, turntable) => When::Sequence {
                    frames,
                    fps,
                    turntable: turntable.map(|t| t.0),
                },
            },
            look,
            quiet: cli.quiet,
        }),
        Command::Inspect { scene } => {
            load_without_drawing(&scene_path(scene.as_deref()), &Default::default())
                .map(|s| terminal::print_text(&inspect(&s)))
                .map_err(Failure::from)
        }
        Command::Check { scene, strict } => check_command(scene.as_deref(), strict),
        Command::Bench { quick, what } => bench_command(what, quick),
        Command::Report {
            scene,
            out,
            quick,
            stability,
        } => {
            if stability {
                stability_command()
            } else {
                report_command(scene.as_deref(), &out, quick)
            }
        }
        Command::Init {
            model,
            output,
            force,
            up,
        } => init_command(&model, output, force, up.unwrap_or_default()),
        Command::Materials => {
            terminal::print_text(&materials_table());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(problems)) => {
            terminal::eprint_each(problems.diagnostics().iter().map(String::as_str));
            ExitCode::from(2)
        }
        Err(Failure::Other(message)) => {
            terminal::eprint(&format!("phong: error: {message}"));
            ExitCode::from(1)
        }
    }
}

/// A command-line value that cannot work: reported like bad input, naming the command.
fn bad_argument(command: &str, message: String) -> Failure {
    Failure::Input(
        crate::core::error::InputError::new(Path::new(&format!("phong {command}")), message).into(),
    )
}

fn scene_path(scene: Option<&Path>) -> PathBuf {
    scene.map_or_else(source::builtin_scene_path, Path::to_path_buf)
}

/// Loads a scene, checking its assets against `limits`.
fn load(scene: Option<&Path>, limits: Limits) -> Result<LoadedScene, Problems> {
    load_with(&scene_path(scene), limits, &assets::Overrides::default())
}

/// Loads a scene with the command line's `overrides`, printing its warnings.
fn load_with(
    scene: &Path,
    limits: Limits,
    overrides: &assets::Overrides,
) -> Result<LoadedScene, Problems> {
    let loaded = assets::load_scene_with(scene, &mut AssetCache::new(limits), overrides)?;
    for warning in &loaded.warnings {
        log::warn!(target: DIAGNOSTICS, "{}", warning.diagnostic(Severity::Warning));
    }
    Ok(loaded)
}

/// Loads a scene for a command that draws nothing (`check`, `inspect`, `init`), printing its
/// warnings: against the limits every WebGPU device has, so no graphics device is opened (44 ms
/// and 75 MiB on lavapipe). Only a scene that fails so is read again against this machine's
/// device, where that holds more: a texture past 8192 pixels a side, say.
fn load_without_drawing(
    scene: &Path,
    overrides: &assets::Overrides,
) -> Result<LoadedScene, Problems> {
    let read = |limits| assets::load_scene_with(scene, &mut AssetCache::new(limits), overrides);
    let loaded = read(Limits::default()).or_else(|problems| {
        let wider = Gpu::headless()
            .ok()
            .map(|gpu| gpu.asset_limits())
            .filter(|device| {
                device.max_texture_side > Limits::default().max_texture_side
                    || device.max_buffer_bytes > Limits::default().max_buffer_bytes
            });
        match wider {
            Some(limits) => read(limits),
            None => Err(problems),
        }
    })?;
    for warning in &loaded.warnings {
        log::warn!(target: DIAGNOSTICS, "{}", warning.diagnostic(Severity::Warning));
    }
    Ok(loaded)
}

/// `--time` of `command`: a scene time is finite and not negative.
fn check_scene_time(command: &str, seconds: f64) -> Result<(), Failure> {
    if seconds.is_finite() && seconds >= 0.0 {
        Ok(())
    } else {
        Err(bad_argument(
            command,
            format!("--time {seconds} must be a finite number of seconds, 0 or more"),
        ))
    }
}

/// What `phong render` was asked for.
struct RenderJob {
    scene: Option<PathBuf>,
    output: Option<PathBuf>,
    settings: RenderSettings,
    when: When,
    look: LookArgs,
    quiet: bool,
}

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

fn render_command(job: RenderJob) -> Result<(), Failure> {
    let settings = job.settings;
    settings
        .validate()
        .map_err(|e| bad_argument("render", e.to_string()))?;
    match job.when {
        When::Still { time } => check_scene_time("render", time)?,
        When::Sequence { fps, .. } if !(fps.is_finite() && fps > 0.0) => {
            return Err(bad_argument(
                "render",
                format!("--fps {fps} must be a finite number of frames per second, above 0"),
            ));
        }
        When::Sequence { .. } => {}
    }
    let (sequence, turntable) = match job.when {
        When::Still { .. } => (false, None),
        When::Sequence { turntable, .. } => (true, turntable),
    };
    let scene_path = scene_path(job.scene.as_deref());
    let output_path = job
        .output
        .unwrap_or_else(|| output::default_path(&scene_path, sequence, turntable.is_some()));
    let output =
        output::Output::parse(&output_path, sequence).map_err(|e| bad_argument("render", e))?;

    let overrides = job.look.overrides("render", &scene_path)?;
    let gpu = Gpu::headless().map_err(|e| Failure::Other(e.to_string()))?;
    let mut loaded = load_with(&scene_path, gpu.asset_limits(), &overrides)?;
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
        camera.animations.push(turntable_spin(camera, period));
    }
    // The World holds all the frames need: the loaded scene goes before the GPU work starts,
    // which would otherwise come on top of both (a million objects: 2.7 GB at the peak, under
    // 2 GB without it), and what reading it left behind goes before the World is filled.
    release_freed_memory();
    let mut world = crate::ecs::scene_world(&loaded);
    world.insert_resource(job.look.aids());
    drop(loaded);
    release_freed_memory();
    let mut renderer = render::SceneRenderer::with_world(gpu, world, settings)
        .map_err(|e| Failure::Other(e.to_string()))?;
    let (frames, fps) = match job.when {
        When::Still { time } => (Frames::Still(time), 1.0),
        When::Sequence {
            frames: Some(range),
            fps,
            ..
        } => (Frames::AtRate { range, fps }, fps),
        When::Sequence {
            frames: None,
            fps,
            turntable,
        } => {
            let period = turntable.expect("a sequence without --frames is a turntable's");
            (Frames::turntable_loop(period, fps)?, fps)
        }
    };
    // A file that cannot be written is the user's path to fix: exit 2, as bad input.
    let unwritable = |e: String| bad_argument("render", e);
    let mut sink = output::FrameSink::open(output, fps).map_err(unwritable)?;
    let progress = progress_bar(frames.count(), job.quiet || !sequence);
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

/// Hands the memory freed so far back to the system. A loaded scene is millions of small
/// allocations; freed, most of them stay with the C allocator, which would count toward the
/// peak again when the GPU driver (lavapipe's, on the CPU) asks the system for its own.
fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim takes a byte count to keep and touches only the allocator's free
    // lists, which it locks.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// The frames `render` draws, each with its number and the scene time it shows.
enum Frames {
    Still(f64),
    /// Frame k shows k / fps: exactly what `--time k/fps` shows.
    AtRate {
        range: output::FrameRange,
        fps: f64,
    },
    /// One seamless loop of `frames` frames: frame k shows k · period / frames, so the step from
    /// the last back to the first is a step like any other.
    Loop {
        frames: u32,
        period: f64,
    },
}

impl Frames {
    /// The turntable's loop at about `fps`.
    fn turntable_loop(period: f64, fps: f64) -> Result<Self, Failure> {
        let frames = (period * fps).round().max(1.0);
        if frames > f64::from(u32::MAX) {
            return Err(bad_argument(
                "render",
                format!(
                    "--turntable {period}s at {fps} fps is more than {} frames",
                    u32::MAX
                ),
            ));
        }
        Ok(Self::Loop {
            frames: frames as u32,
            period,
        })
    }

    fn count(&self) -> u64 {
        match self {
            Self::Still(_) => 1,
            Self::AtRate { range, .. } => u64::from(range.end - range.first),
            Self::Loop { frames, .. } => u64::from(*frames),
        }
    }

    /// Frame numbers with their scene times, made as they are drawn.
    fn times(&self) -> Box<dyn Iterator<Item = (u32, f64)> + '_> {
        match *self {
            Self::Still(time) => Box::new(std::iter::once((0, time))),
            Self::AtRate { range, fps } => {
                Box::new(range.frames().map(move |k| (k, f64::from(k) / fps)))
            }
            Self::Loop { frames, period } => {
                Box::new((0..frames).map(move |k| (k, f64::from(k) * period / f64::from(frames))))
            }
        }
    }
}

/// The camera going once round its target about its up axis in `period` seconds, starting
/// where it stands.
fn turntable_spin(
    camera: &crate::scene::CameraDesc,
    period: f64,
) -> crate::core::animation::Animation {
    let to_target = glam::DVec3::from(camera.target) - glam::DVec3::from(camera.eye);
    crate::core::animation::Animation::Spin(crate::core::animation::Spin {
        axis: camera.up,
        period,
        phase_degrees: 0.0,
        pivot: to_target.into(),
    })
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

fn view_command(options: crate::viewer::ViewOptions) -> Result<(), Failure> {
    let settings = RenderSettings::sized(options.size.0, options.size.1, options.msaa);
    settings
        .validate()
        .map_err(|e| bad_argument("view", e.to_string()))?;
    check_scene_time("view", options.start_time)?;
    let budget = options.moving_budget_seconds;
    if !(budget.is_finite() && budget >= 0.0) {
        return Err(bad_argument(
            "view",
            format!(
                "--moving-budget {} must be a finite number of milliseconds, 0 or more",
                budget * 1e3
            ),
        ));
    }
    if let Some(screenshot) = &options.screenshot {
        output::StillFormat::of(screenshot).map_err(|e| bad_argument("view", e))?;
    }
    crate::viewer::run(options).map_err(|e| match e {
        crate::viewer::ViewerError::Scene(problems) => Failure::Input(problems),
        crate::viewer::ViewerError::Unwritable(why) => bad_argument("view", why),
        other => Failure::Other(other.to_string()),
    })
}

fn report_command(scene: Option<&Path>, out: &Path, quick: bool) -> Result<(), Failure> {
    // Before minutes of measuring, not after.
    std::fs::create_dir_all(out)
        .map_err(|e| bad_argument("report", format!("cannot create {}: {e}", out.display())))?;
    let loaded = load(scene, Limits::default())?;
    let plan = if quick {
        crate::report::LadderPlan::quick()
    } else {
        crate::report::LadderPlan::full()
    };
    let ladder =
        crate::report::error_ladder(&loaded, &plan).map_err(|e| Failure::Other(e.to_string()))?;
    let rungs = &ladder.rungs;
    let worst = ladder
        .worst_flip_map
        .as_ref()
        .map_or(String::new(), |(label, _)| {
            format!("The ꟻLIP error map of the worst setting, {label}: flip_worst.png.\n\n")
        });
    let markdown = format!(
        "# phong report: {}\n\n{}\n{worst}{}\n{}",
        loaded.path.display(),
        crate::report::ladder_markdown(rungs, plan.truth_samples_per_axis),
        crate::report::drift_markdown(&loaded),
        crate::report::smoothing_markdown()
    );
    let write = |name: &str, text: &str| {
        std::fs::write(out.join(name), text).map_err(|e| {
            bad_argument(
                "report",
                format!("cannot write {}: {e}", out.join(name).display()),
            )
        })
    };
    write("report.md", &markdown)?;
    write("ladder.csv", &crate::report::ladder_csv(rungs))?;
    crate::report::plot_ladder(rungs, &out.join("error_vs_time.svg"))
        .map_err(|e| bad_argument("report", e))?;
    if let Some((_, map)) = &ladder.worst_flip_map {
        let path = out.join("flip_worst.png");
        map.save(&path)
            .map_err(|e| bad_argument("report", format!("cannot write {}: {e}", path.display())))?;
    }
    terminal::print_text(&markdown);
    terminal::print(&format!(
        "wrote {}/report.md, ladder.csv, error_vs_time.svg, flip_worst.png",
        out.display()
    ));
    Ok(())
}

fn stability_command() -> Result<(), Failure> {
    let gpu = Gpu::headless().map_err(|e| Failure::Other(e.to_string()))?;
    let results: Vec<_> = crate::report::stability::cases()
        .iter()
        .map(|case| crate::report::stability::run(case, &gpu))
        .collect();
    terminal::print_text(&crate::report::stability::markdown(&results));
    let failed = results.iter().filter(|r| !r.passed).count();
    if failed == 0 {
        terminal::print_text(&format!("\n{} passed, 0 failed", results.len()));
        Ok(())
    } else {
        Err(Failure::Other(format!(
            "{failed} of {} stability cases failed",
            results.len()
        )))
    }
}

fn check_command(scene: Option<&Path>, strict: bool) -> Result<(), Failure> {
    let overrides = assets::Overrides {
        strict,
        ..Default::default()
    };
    let loaded = load_without_drawing(&scene_path(scene), &overrides)?;
    let triangles = loaded.triangle_count();
    let parts: usize = loaded.objects.iter().map(|o| o.parts.len()).sum();
    terminal::print(&format!(
        "{}: ok ({}, {}, {}, {}, {})",
        loaded.path.display(),
        count(loaded.objects.len(), "object"),
        count(parts, "part"),
        count(triangles, "triangle"),
        count(loaded.desc.lights.len(), "light"),
        count(loaded.warnings.len(), "warning"),
    ));
    Ok(())
}

/// One line per image the scene loaded: its file, size, and each map it is for.
fn write_textures(out: &mut String, scene: &LoadedScene) {
    if scene.textures.is_empty() {
        return;
    }
    // By image index: its file, and "diffuse map of crate/wood" for each use, in first-use order.
    let mut images: BTreeMap<usize, (&Path, Vec<String>)> = BTreeMap::new();
    for object in &scene.objects {
        for part in &object.parts {
            for role in material::MapRole::ALL {
                let (Some(&index), Some(path)) =
                    (part.maps.get(role), part.material.maps.get(role))
                else {
                    continue;
                };
                let (_, uses) = images.entry(index).or_insert((path, Vec::new()));
                let used = format!("{role} map of {}", part.material.name);
                if !uses.contains(&used) {
                    uses.push(used);
                }
            }
        }
    }
    let _ = writeln!(out, "textures");
    for (index, (file, uses)) in images {
        let image = &scene.textures[index];
        let _ = writeln!(
            out,
            "  {}: {}x{}, {}",
            terminal::visible(&file.display().to_string()),
            image.width,
            image.height,
            terminal::visible(&uses.join(", "))
        );
    }
}

/// "1 object", "2 objects".
fn count(n: usize, thing: &str) -> String {
    if n == 1 {
        format!("1 {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

/// One line per drawn entity, read from the World the scene spawns, then the lights as the scene
/// file writes them. Numbers are shown to six significant digits: what the scene said, not its
/// f32 rounding.
pub fn inspect(scene: &LoadedScene) -> String {
    let mut world = crate::ecs::scene_world(scene);
    let meshes = world.resource::<crate::ecs::components::Meshes>().0.clone();
    // Names from files are made visible here: one holding a newline would start a row.
    let shown = |text: &dyn std::fmt::Display| terminal::visible(&text.to_string()).into_owned();
    let mut out = format!("scene {}\nobjects\n", shown(&scene.path.display()));
    for object in &scene.objects {
        let groups = match object.reading {
            Reading::Standard => "standard".to_string(),
            Reading::Closing => "closing (the scene says so)".to_string(),
            Reading::ClosingDetected { line } => format!(
                "closing (detected: the `g` on line {line} follows faces and gets none of its own; `groups: Standard` reads it as tobj does)"
            ),
        };
        let model = object.transform.transform().matrix();
        let bounds = object
            .parts
            .iter()
            .filter_map(|part| part.mesh.bounds_under(model))
            .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)))
            .map_or("no vertices".to_string(), |(lo, hi)| {
                format!(
                    "bounds {} to {}",
                    vector(lo.to_array()),
                    vector(hi.to_array())
                )
            });
        let _ = writeln!(
            out,
            "  {}: {}, {}, groups read {groups}, {bounds}",
            shown(&object.name),
            shown(&object.obj.display()),
            count(object.parts.len(), "part"),
        );
    }
    let _ = writeln!(
        out,
        "{:<22} {:<16} {:>9}  {:<18} source",
        "entity", "object", "triangles", "material"
    );
    let mut parts = world.query_filtered::<(&Name, Option<&PartOf>, &MeshId, &Surface), Without<crate::ecs::components::LightMarker>>();
    for (name, object, mesh, surface) in parts.iter(&world) {
        let mesh = &meshes[mesh.0 as usize];
        let colored = if mesh.colors.is_empty() {
            ""
        } else {
            ", vertex colours"
        };
        let _ = writeln!(
            out,
            "{:<22} {:<16} {:>9}  {:<18} {}{colored}",
            shown(&name.as_str()),
            shown(&object.map_or("", |o| o.0.as_str())),
            mesh.triangle_count(),
            shown(&surface.material.name),
            shown(&surface.source)
        );
    }
    write_textures(&mut out, scene);
    // Lights as the scene file writes them (their colours before any sRGB decoding).
    let _ = writeln!(out, "lights");
    let rgb = |v: [f32; 3]| vector(v.map(f64::from));
    let falloff = |a: Option<[f32; 3]>| a.map_or("none".to_string(), rgb);
    let shadows = |on: bool| if on { ", shadows" } else { "" };
    for (i, light) in scene.desc.lights.iter().enumerate() {
        let (place, [ambient, diffuse, specular]) = match light {
            LightDesc::Point(p) => (
                format!(
                    "point at {}, attenuation {}{}",
                    vector(p.position),
                    falloff(p.attenuation),
                    shadows(p.shadows)
                ),
                [p.ambient, p.diffuse, p.specular],
            ),
            LightDesc::Spot(s) => (
                format!(
                    "spot at {} along {}, cone {}° to {}°, attenuation {}{}",
                    vector(s.position),
                    vector(s.direction),
                    significant(f64::from(s.inner_degrees)),
                    significant(f64::from(s.outer_degrees)),
                    falloff(s.attenuation),
                    shadows(s.shadows)
                ),
                [s.ambient, s.diffuse, s.specular],
            ),
            LightDesc::Directional(d) => (
                format!(
                    "directional along {}{}",
                    vector(d.direction),
                    shadows(d.shadows)
                ),
                [d.ambient, d.diffuse, d.specular],
            ),
            LightDesc::Headlight(h) => (
                "headlight, along the view".to_string(),
                [h.ambient, h.diffuse, h.specular],
            ),
        };
        let _ = writeln!(
            out,
            "  light {i}: {place}, ambient {}, diffuse {}, specular {}",
            rgb(ambient),
            rgb(diffuse),
            rgb(specular)
        );
    }
    out
}

/// `(x, y, z)` to six significant digits.
fn vector(v: [f64; 3]) -> String {
    format!(
        "({}, {}, {})",
        significant(v[0]),
        significant(v[1]),
        significant(v[2])
    )
}

/// `x` to six significant digits, trailing zeros left out: -0.40000004 (an f32 0.4) is -0.4.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{}", if x == 0.0 { 0.0 } else { x });
    }
    let decimals = (6 - x.abs().log10().floor() as i32 - 1).clamp(0, 17) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

fn init_command(
    model: &Path,
    output: Option<PathBuf>,
    force: bool,
    up: assets::model::UpAxis,
) -> Result<(), Failure> {
    if !assets::model::is_model(model) {
        return Err(bad_argument(
            "init",
            format!(
                "{}: name a model (.obj) to make a scene for",
                model.display()
            ),
        ));
    }
    let output = output.unwrap_or_else(|| {
        let mut name = model.file_stem().unwrap_or_default().to_os_string();
        name.push(".ron");
        PathBuf::from(name)
    });
    // Also what keeps `-o MODEL.obj --force` from writing the scene over the model.
    if !assets::model::is_scene_file(&output) {
        return Err(bad_argument(
            "init",
            format!(
                "{}: a scene file is named .ron (`phong view` opens it by that)",
                output.display()
            ),
        ));
    }
    if output.exists() && !force {
        return Err(bad_argument(
            "init",
            format!("{} exists already: --force replaces it", output.display()),
        ));
    }
    let overrides = assets::Overrides {
        up,
        ..Default::default()
    };
    let loaded = load_without_drawing(model, &overrides)?;
    let folder = match output.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(folder)
        .map_err(|e| bad_argument("init", format!("cannot create {}: {e}", folder.display())))?;
    let obj = relative_to(folder, model);
    let Some(obj) = obj.to_str() else {
        return Err(bad_argument(
            "init",
            format!(
                "{}: the name is not UTF-8, and a RON scene names its model in UTF-8 text: rename the model, or link it under a UTF-8 name",
                model.display()
            ),
        ));
    };
    let text = assets::model::scene_ron(&loaded.desc, obj);
    output::write_file(&output, text.as_bytes()).map_err(|e| bad_argument("init", e))?;
    terminal::print(&format!(
        "wrote {}: open it with `phong view {}`",
        output.display(),
        output.display()
    ));
    Ok(())
}

/// `file` as seen from `folder`, with `..` where it lies outside it, so the scene keeps
/// finding its model when both move together. Worked on the text of the paths, as the loader
/// resolves them (a symbolic link is not followed, so `mtllib` is looked for where the model
/// is named); the absolute path where a folder cannot be known.
fn relative_to(folder: &Path, file: &Path) -> PathBuf {
    let absolute = |p: &Path| std::path::absolute(p).map(|p| source::normalize(&p));
    let (Ok(from), Ok(to)) = (absolute(folder), absolute(file)) else {
        return file.to_path_buf();
    };
    let shared = from
        .components()
        .zip(to.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut relative: PathBuf = from.components().skip(shared).map(|_| "..").collect();
    relative.extend(to.components().skip(shared));
    relative
}

/// The presets with their numbers, as `phong materials` prints them, each column as wide as
/// its widest entry.
pub fn materials_table() -> String {
    // Shortest exact form, so the table's own digits come back (0.01175, not 0.0117).
    let rgb = |v: glam::Vec3| format!("{} {} {}", v.x, v.y, v.z);
    let header = ["preset", "ambient", "diffuse", "specular", "shininess"];
    let rows: Vec<[String; 5]> = material::presets()
        .iter()
        .map(|m| {
            [
                m.name.clone(),
                rgb(m.ambient),
                rgb(m.diffuse),
                rgb(m.specular),
                format!("{:.3}", m.shininess),
            ]
        })
        .collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.len());
        }
    }
    let line = |cells: [&str; 5]| {
        let [name, ambient, diffuse, specular, shininess] = cells;
        let [w0, w1, w2, w3, w4] = widths;
        format!("{name:<w0$}  {ambient:<w1$}  {diffuse:<w2$}  {specular:<w3$}  {shininess:>w4$}\n")
    };
    let mut out = line(header);
    for row in &rows {
        out.push_str(&line(row.each_ref().map(String::as_str)));
    }
    out
}
