//! The `phong` command line: what clap reads (`args`), one small function per subcommand (`render`
//! and `init` in files of their own), the tables `inspect` and `materials` print
//! (`tables`), and what a stop signal does (`signals`).
//!
//! Owns what the user types and what is printed back, and the exit codes: 0 success, 2 bad
//! input (a scene or asset problem, bad arguments, or an output path that cannot be written),
//! 1 anything else (no graphics device, a device error). The work itself lives in the library
//! modules.

mod args;
mod init;
mod render;
mod signals;
mod tables;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;

use crate::assets::{self, AssetCache, Limits, LoadedScene, source};
use crate::core::error::{DIAGNOSTICS, Problems, Severity};
use crate::core::terminal;
use crate::output;
use crate::render::{Gpu, RenderSettings};

pub use args::{
    BenchCommand, ColorArg, Command, FrameArgs, LightingArg, LookArgs, RenderArgs, ViewArgs,
};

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
        BenchCommand::Reload { obj, edits } => crate::bench::reload_latency(
            obj.as_deref(),
            if quick { 2 } else { edits },
            crate::bench::TextureEdits {
                side: if quick { 1024 } else { 8192 },
                edits: if quick { 2 } else { edits.min(5) },
            },
        ),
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
            orbit_shadows,
        } => {
            let (frames, parts) = if quick {
                (3, parts.min(500))
            } else {
                (frames, parts)
            };
            if interactive {
                crate::bench::moving_frame_cost(&scenes, frames)
            } else if orbit_shadows {
                crate::bench::orbit_shadow_cost(&scenes, frames)
            } else {
                crate::bench::frame_cost(&scenes, parts, frames)
            }
        }
    };
    table
        .map(|table| terminal::print_text(&table))
        .map_err(|e| Failure::Other(e.to_string()))
}

/// The files a benchmark reads, loaded once before seconds of measuring: one that does not load
/// is the user's to mend, said as every command says it (exit 2).
fn check_bench_inputs(paths: &[&Path]) -> Result<(), Failure> {
    for path in paths {
        load_without_drawing(path, &Default::default())?;
    }
    Ok(())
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
        Command::View(args) => view_command(args),
        Command::Render(args) => render::render_command(args, cli.quiet),
        Command::Inspect { scene } => {
            load_without_drawing(&scene_path(scene.as_deref()), &Default::default())
                .map(|s| terminal::print_text(&tables::inspect(&s)))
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
        } => init::init_command(&model, output, force, up.unwrap_or_default()),
        Command::Materials => {
            terminal::print_text(&tables::materials_table());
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
    load_with(
        &scene_path(scene),
        AssetCache::new(limits),
        &assets::Overrides::default(),
    )
}

/// Loads a scene through `cache` with the command line's `overrides`, printing its warnings.
fn load_with(
    scene: &Path,
    mut cache: AssetCache,
    overrides: &assets::Overrides,
) -> Result<LoadedScene, Problems> {
    let loaded = assets::load_scene_with(scene, &mut cache, overrides)?;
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
    let read = |limits| load_with(scene, AssetCache::drawing_nothing(limits), overrides);
    read(Limits::default()).or_else(|problems| match Gpu::wider_asset_limits() {
        Some(limits) => read(limits),
        None => Err(problems),
    })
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

fn view_command(args: ViewArgs) -> Result<(), Failure> {
    let scene = scene_path(args.scene.as_deref());
    let options = crate::viewer::ViewOptions {
        overrides: args.look.overrides("view", &scene)?,
        scene,
        size: (args.frame.width, args.frame.height),
        msaa: args.frame.msaa,
        frames: args.frames,
        screenshot: args.screenshot,
        screenshot_scale: args.screenshot_scale,
        moving_budget_seconds: args.moving_budget / 1e3,
        aids: args.look.aids(),
        lighting: args.look.lighting(),
        start_time: args.time,
    };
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
    let markdown = crate::report::write_report(&loaded, &plan, out).map_err(|e| match e {
        crate::report::ReportError::Unwritable(why) => bad_argument("report", why),
        crate::report::ReportError::Render(e) => Failure::Other(e.to_string()),
    })?;
    terminal::print_text(&markdown);
    terminal::print(&format!(
        "wrote {}/{}",
        out.display(),
        crate::report::REPORT_FILES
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
        "{}: ok ({}, {}, {}{}, {}, {})",
        loaded.path.display(),
        tables::count(loaded.objects.len(), "object"),
        tables::count(parts, "part"),
        tables::count(triangles, "triangle"),
        tables::lines_and_points(loaded.line_count(), loaded.point_count()),
        tables::count(loaded.desc.lights.len(), "light"),
        tables::count(loaded.warnings.len(), "warning"),
    ));
    Ok(())
}
