//! What `phong` takes on its command line: the subcommands and their arguments as clap reads
//! them, with the parsers of the values clap cannot read by itself.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand, ValueEnum};

use super::{Failure, bad_argument};
use crate::assets;
use crate::core::color::ColorMode;
use crate::ecs::components::ViewAids;
use crate::output;
use crate::render::{self, RenderSettings};
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene to a PNG or JPEG, or a sequence of frames to numbered images or an
    /// animated GIF (the built-in Cornell box when no scene is given).
    // A negative --time or --fps then reaches its own message, not clap's advice to write `-- -1`
    // (which would make it the scene).
    #[command(allow_negative_numbers = true)]
    Render(RenderArgs),
    /// Open a scene in a window (the built-in Cornell box when no scene is given), with an
    /// orbit camera, animation, and hot reload of the scene file and its assets.
    #[command(
        after_help = format!("Controls: {}", crate::viewer::CONTROLS),
        allow_negative_numbers = true
    )]
    View(ViewArgs),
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

/// `phong render`'s arguments.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The scene file (RON) or a bare model (OBJ) [default: the built-in Cornell box].
    pub scene: Option<PathBuf>,
    /// Where to write: NAME.png or NAME.jpg; with --frames, a pattern such as
    /// 'out/frame_{frame:04}.png' or NAME.gif [default: the scene's stem + .png, or
    /// + _{frame:04}.png for a sequence, in the current folder].
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub frame: FrameArgs,
    /// The scene time to render, in seconds: the same moment the viewer shows at that time.
    #[arg(long, default_value_t = 0.0, conflicts_with = "frames")]
    pub time: f64,
    /// Render a sequence: frames A..B (B not included), A..=B, or N (0..N); frame k shows
    /// scene time k / fps, exactly what --time k/fps shows.
    #[arg(long, value_name = "RANGE", allow_hyphen_values = true)]
    pub frames: Option<output::FrameRange>,
    /// Frames per second of scene time in a sequence, and the GIF's playback rate.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Take the camera once around its target in this time (`4s`, `4`), as a sequence of
    /// one loop [default output: the scene's stem + _turntable.gif].
    #[arg(
        long,
        value_name = "SECONDS",
        conflicts_with = "time",
        allow_hyphen_values = true
    )]
    pub turntable: Option<output::Seconds>,
    #[command(flatten)]
    pub look: LookArgs,
}

/// `phong view`'s arguments.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// The scene file (RON) or a bare model (OBJ) [default: the built-in Cornell box].
    pub scene: Option<PathBuf>,
    #[command(flatten)]
    pub frame: FrameArgs,
    #[command(flatten)]
    pub look: LookArgs,
    /// The scene time to start at, in seconds.
    #[arg(long, default_value_t = 0.0)]
    pub time: f64,
    /// Render this many frames, frame k at scene time --time + k/60 s, then exit: a scene
    /// that does not load exits 2.
    #[arg(long, value_name = "N", value_parser = frame_count)]
    pub frames: Option<u32>,
    /// With --frames, save the last frame to this PNG or JPEG.
    #[arg(long, requires = "frames")]
    pub screenshot: Option<PathBuf>,
    /// Screenshots (P, --screenshot) are drawn again offscreen at this many times the
    /// window's width and height, 1 to 8: a 4K image from a small window.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=8))]
    pub screenshot_scale: u32,
    /// While the camera moves, frames slower than this many milliseconds are drawn at a
    /// lower resolution (down to a quarter a side) and scaled up; the frame after it stops
    /// is whole. 0: always whole.
    #[arg(long, value_name = "MS", default_value_t = 50.0)]
    pub moving_budget: f64,
}

/// What `phong bench` measures.
#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Reload latency: file edit → change applied → frame drawn, p50 and p95; then the frames
    /// drawn while an 8192x8192 texture is edited (at most 5 times) and loads again.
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
    /// Frame cost: the engine's frame against a bare wgpu program drawing the same triangles
    /// with a shader of its own (same camera, lights, materials, size and samples), and against
    /// one draw of them through the engine's shader, no ECS.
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
        /// Instead: frames of the camera going round each scene with every light casting
        /// shadows, against the same frames with none.
        #[arg(long, conflicts_with_all = ["parts", "interactive"])]
        orbit_shadows: bool,
    },
}

/// `view --frames`: a count, where `render --frames` takes a range.
fn frame_count(text: &str) -> Result<u32, String> {
    text.parse().map_err(|_| {
        format!("{text:?} is not a number of frames: view draws N frames (render takes ranges such as 0..30)")
    })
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
    pub(super) fn overrides(
        &self,
        command: &str,
        scene: &Path,
    ) -> Result<assets::Overrides, Failure> {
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

    pub(super) fn aids(&self) -> ViewAids {
        ViewAids {
            grid: self.grid,
            edges: self.edges,
        }
    }

    pub(super) fn lighting(&self) -> render::Lighting {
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
    pub(super) fn settings(&self) -> RenderSettings {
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
