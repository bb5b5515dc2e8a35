//! The `phong` command line: argument parsing and one small function per subcommand.
//!
//! Owns what the user types and what is printed back, and the exit codes: 0 success, 2 bad
//! input (a scene or asset problem, or bad arguments), 1 anything else (no graphics device, an
//! unwritable output). The work itself lives in the library modules.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use bevy_ecs::prelude::*;
use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::assets::source;
use crate::assets::{self, AssetCache, Limits, LoadedScene, Reading};
use crate::core::color::ColorMode;
use crate::core::error::Problems;
use crate::core::material;
use crate::core::transform::Transform;
use crate::ecs::components::{Light, LightKind, MeshId, PartOf, Surface};
use crate::render::{self, Gpu, RenderSettings};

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
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene to a PNG (the built-in Cornell box when no scene is given).
    Render {
        /// The scene file (RON).
        scene: Option<PathBuf>,
        /// Where to write the image [default: the scene's stem + .png, in the current folder].
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        frame: FrameArgs,
        /// The scene time to render, in seconds: the same moment the viewer shows at that time.
        #[arg(long, default_value_t = 0.0)]
        time: f64,
        /// Override the scene's colour pipeline.
        #[arg(long, value_enum)]
        color: Option<ColorArg>,
        /// Where the Phong terms are evaluated.
        #[arg(long, value_enum, default_value_t = LightingArg::PerFragment)]
        lighting: LightingArg,
    },
    /// Open a scene in a window (the built-in Cornell box when no scene is given), with an
    /// orbit camera, animation, and hot reload of the scene file and its assets.
    #[command(after_help = format!("Controls: {}", crate::viewer::CONTROLS))]
    View {
        scene: Option<PathBuf>,
        #[command(flatten)]
        frame: FrameArgs,
        /// Render this many frames (1/60 s of scene time each), then exit.
        #[arg(long)]
        frames: Option<u32>,
        /// With --frames, save the last frame to this PNG.
        #[arg(long, requires = "frames")]
        screenshot: Option<PathBuf>,
    },
    /// Print one line per entity (name, triangles, material and where it came from) and the
    /// lights.
    Inspect { scene: Option<PathBuf> },
    /// Load everything a scene names and print every problem; exit 0 when good, 2 when not.
    Check { scene: Option<PathBuf> },
    /// Print the 24 material presets.
    Materials,
    /// Measure error against run time (GPU ladder against the f64 reference), drift against
    /// run time and camera smoothing; write them as Markdown, CSV and an SVG plot.
    Report {
        scene: Option<PathBuf>,
        /// Where to write report.md, ladder.csv and error_vs_time.svg.
        #[arg(long, default_value = "report")]
        out: PathBuf,
        /// Small sizes and few frames: seconds instead of minutes.
        #[arg(long)]
        quick: bool,
        /// Run the stability suite instead: one row per extreme case; exit 1 if any fails.
        #[arg(long)]
        stability: bool,
    },
    /// Measure and print a table: `reload` times file edit → change applied → frame drawn.
    Bench {
        #[arg(value_enum)]
        what: BenchKind,
        /// The OBJ to load (its folder's files are copied to a temp folder) [default: the
        /// built-in Cornell box].
        #[arg(long)]
        obj: Option<PathBuf>,
        /// Edits of each kind.
        #[arg(long, default_value_t = 20)]
        edits: usize,
    },
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BenchKind {
    Reload,
}

/// Image size and antialiasing, shared by `render` and `view`.
#[derive(Args, Clone, Copy, Debug)]
pub struct FrameArgs {
    #[arg(long, default_value_t = 800)]
    pub width: u32,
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

pub fn run(cli: Cli) -> ExitCode {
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
            frames,
            screenshot,
        } => view_command(crate::viewer::ViewOptions {
            scene: scene_path(scene.as_deref()),
            size: (frame.width, frame.height),
            msaa: frame.msaa,
            frames,
            screenshot,
        }),
        Command::Render {
            scene,
            output,
            frame,
            time,
            color,
            lighting,
        } => render_command(
            scene,
            output,
            RenderSettings {
                lighting: match lighting {
                    LightingArg::PerFragment => render::Lighting::PerFragment,
                    LightingArg::PerVertex => render::Lighting::PerVertex,
                },
                ..frame.settings()
            },
            time,
            color,
        ),
        Command::Inspect { scene } => load(scene.as_deref(), device_limits())
            .map(|s| print!("{}", inspect(&s)))
            .map_err(Failure::from),
        Command::Check { scene } => check_command(scene.as_deref()),
        Command::Bench {
            what: BenchKind::Reload,
            obj,
            edits,
        } => crate::bench::reload_latency(obj.as_deref(), edits.max(1))
            .map(|table| print!("{table}"))
            .map_err(|e| Failure::Other(e.to_string())),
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
        Command::Materials => {
            print!("{}", materials_table());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(problems)) => {
            eprintln!("{problems}");
            ExitCode::from(2)
        }
        Err(Failure::Other(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
    }
}

/// A command-line value that cannot work: reported like bad input, naming the command.
fn bad_argument(command: &str, message: String) -> Failure {
    Failure::Input(Problems(vec![crate::core::error::InputError::new(
        Path::new(&format!("phong {command}")),
        message,
    )]))
}

fn scene_path(scene: Option<&Path>) -> PathBuf {
    scene.map_or_else(source::builtin_scene_path, Path::to_path_buf)
}

/// Loads a scene, checking its assets against `limits`.
fn load(scene: Option<&Path>, limits: Limits) -> Result<LoadedScene, Problems> {
    let loaded = assets::load_scene_cached(&scene_path(scene), &mut AssetCache::new(limits))?;
    for warning in &loaded.warnings {
        log::warn!("{warning}");
    }
    Ok(loaded)
}

/// The limits of this machine's graphics device, or every WebGPU device's where there is none:
/// what `check` and `inspect` hold assets to.
fn device_limits() -> Limits {
    Gpu::headless().map_or_else(
        |e| {
            log::info!("checking against WebGPU's default limits: {e}");
            Limits::default()
        },
        |gpu| gpu.asset_limits(),
    )
}

fn render_command(
    scene: Option<PathBuf>,
    output: Option<PathBuf>,
    settings: RenderSettings,
    time: f64,
    color: Option<ColorArg>,
) -> Result<(), Failure> {
    settings
        .validate()
        .map_err(|e| bad_argument("render", e.to_string()))?;
    if !(time.is_finite() && time >= 0.0) {
        return Err(bad_argument(
            "render",
            format!("--time {time} must be a finite number of seconds, 0 or more"),
        ));
    }
    let gpu = Gpu::headless().map_err(|e| Failure::Other(e.to_string()))?;
    let mut loaded = load(scene.as_deref(), gpu.asset_limits())?;
    if let Some(color) = color {
        loaded.desc.color = match color {
            ColorArg::Direct => ColorMode::Direct,
            ColorArg::Srgb => ColorMode::Srgb,
        };
    }
    let output = output.unwrap_or_else(|| {
        let stem = loaded
            .path
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy();
        PathBuf::from(format!("{stem}.png"))
    });
    let image = render::render_scene_at(gpu, &loaded, settings, time)
        .map_err(|e| Failure::Other(e.to_string()))?;
    image
        .save(&output)
        .map_err(|e| Failure::Other(format!("cannot write {}: {e}", output.display())))?;
    println!(
        "wrote {} ({}x{})",
        output.display(),
        settings.width,
        settings.height
    );
    Ok(())
}

fn view_command(options: crate::viewer::ViewOptions) -> Result<(), Failure> {
    let settings = RenderSettings::sized(options.size.0, options.size.1, options.msaa);
    settings
        .validate()
        .map_err(|e| bad_argument("view", e.to_string()))?;
    crate::viewer::run(options).map_err(|e| Failure::Other(e.to_string()))
}

fn report_command(scene: Option<&Path>, out: &Path, quick: bool) -> Result<(), Failure> {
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
        std::fs::write(out.join(name), text)
            .map_err(|e| Failure::Other(format!("cannot write {}: {e}", out.join(name).display())))
    };
    std::fs::create_dir_all(out)
        .map_err(|e| Failure::Other(format!("cannot create {}: {e}", out.display())))?;
    write("report.md", &markdown)?;
    write("ladder.csv", &crate::report::ladder_csv(rungs))?;
    crate::report::plot_ladder(rungs, &out.join("error_vs_time.svg")).map_err(Failure::Other)?;
    if let Some((_, map)) = &ladder.worst_flip_map {
        let path = out.join("flip_worst.png");
        map.save(&path)
            .map_err(|e| Failure::Other(format!("cannot write {}: {e}", path.display())))?;
    }
    println!(
        "{markdown}\nwrote {}/report.md, ladder.csv, error_vs_time.svg, flip_worst.png",
        out.display()
    );
    Ok(())
}

fn stability_command() -> Result<(), Failure> {
    let results: Vec<_> = crate::report::stability::cases()
        .iter()
        .map(crate::report::stability::run)
        .collect();
    print!("{}", crate::report::stability::markdown(&results));
    let failed = results.iter().filter(|r| !r.passed).count();
    if failed == 0 {
        println!("\n{} passed, 0 failed", results.len());
        Ok(())
    } else {
        Err(Failure::Other(format!(
            "{failed} of {} stability cases failed",
            results.len()
        )))
    }
}

fn check_command(scene: Option<&Path>) -> Result<(), Failure> {
    let loaded = load(scene, device_limits())?;
    let triangles: usize = loaded
        .objects
        .iter()
        .flat_map(|o| &o.parts)
        .map(|p| p.mesh.triangle_count())
        .sum();
    println!(
        "{}: ok ({} objects, {} parts, {triangles} triangles, {} lights, {} warnings)",
        loaded.path.display(),
        loaded.objects.len(),
        loaded.objects.iter().map(|o| o.parts.len()).sum::<usize>(),
        loaded.desc.lights.len(),
        loaded.warnings.len(),
    );
    Ok(())
}

/// One line per drawn entity, then the lights, read from the World the scene spawns.
pub fn inspect(scene: &LoadedScene) -> String {
    let mut world = crate::ecs::scene_world(scene);
    let meshes = world.resource::<crate::ecs::components::Meshes>().0.clone();
    let mut out = format!("scene {}\nobjects\n", scene.path.display());
    for object in &scene.objects {
        let groups = match object.reading {
            Reading::Standard => "standard".to_string(),
            Reading::Closing => "closing (the scene says so)".to_string(),
            Reading::ClosingDetected { line } => format!(
                "closing (detected: the `g` on line {line} follows faces and gets none of its own; `groups: Standard` reads it as tobj does)"
            ),
        };
        let _ = writeln!(
            out,
            "  {}: {}, {} parts, groups read {groups}",
            object.name,
            object.obj.display(),
            object.parts.len()
        );
    }
    let _ = writeln!(
        out,
        "{:<22} {:<16} {:>9}  {:<18} source",
        "entity", "object", "triangles", "material"
    );
    let mut parts = world.query_filtered::<(&Name, Option<&PartOf>, &MeshId, &Surface), Without<crate::ecs::components::LightMarker>>();
    for (name, object, mesh, surface) in parts.iter(&world) {
        let _ = writeln!(
            out,
            "{:<22} {:<16} {:>9}  {:<18} {}",
            name.as_str(),
            object.map_or("", |o| o.0.as_str()),
            meshes[mesh.0 as usize].triangle_count(),
            surface.material.name,
            surface.source
        );
    }
    let mut lights = world.query::<(&Name, &Light, &Transform)>();
    let _ = writeln!(out, "lights");
    for (name, light, transform) in lights.iter(&world) {
        let place = match light.kind {
            LightKind::Point { attenuation } => format!(
                "point at {}, attenuation {}",
                transform.translation,
                attenuation.map_or("none".to_string(), |a| a.to_string())
            ),
            LightKind::Directional { direction } => format!("directional along {direction}"),
        };
        let _ = writeln!(
            out,
            "  {}: {place}, ambient {}, diffuse {}, specular {}",
            name.as_str(),
            light.ambient,
            light.diffuse,
            light.specular
        );
    }
    out
}

/// The presets with their numbers, as `phong materials` prints them.
pub fn materials_table() -> String {
    let mut out = format!(
        "{:<15} {:<26} {:<26} {:<26} {:>9}\n",
        "preset", "ambient", "diffuse", "specular", "shininess"
    );
    // Shortest exact form, so the table's own digits come back (0.01175, not 0.0117).
    let rgb = |v: glam::Vec3| format!("{} {} {}", v.x, v.y, v.z);
    for m in material::presets() {
        let _ = writeln!(
            out,
            "{:<15} {:<26} {:<26} {:<26} {:>9.3}",
            m.name,
            rgb(m.ambient),
            rgb(m.diffuse),
            rgb(m.specular),
            m.shininess
        );
    }
    out
}
