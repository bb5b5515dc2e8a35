//! `phong report`: how far the GPU image is from the f64 reference for the time it takes, how
//! animated values drift as a run gets long, and the stability suite.
//!
//! Owns the measuring and the tables (Markdown, CSV, and in `plot` an SVG plot), and in `files`
//! the report's files. The renders are
//! the engine's own: `render` for the GPU, `reference` for the ground truth.

pub mod drift;
pub mod exact;
mod files;
mod plot;
pub mod stability;

use std::fmt::Write as _;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;

use crate::assets::LoadedScene;
use crate::ecs::components::Animated;
use crate::reference::{ReferenceImage, ReferenceSettings, render_reference};
use crate::render::{Gpu, Lighting, RenderError, RenderSettings, SceneRenderer};

pub use files::{REPORT_FILES, ReportError, write_report};
pub use plot::plot_ladder;

/// How much to measure: the full ladder by hand, a small one in tests.
#[derive(Clone, Debug, PartialEq)]
pub struct LadderPlan {
    pub sizes: Vec<(u32, u32)>,
    /// N of the N×N-sample reference everything is compared with.
    pub truth_samples_per_axis: u32,
    /// Timed frames per GPU rung, after warm-up; the median is reported.
    pub frames: usize,
}

impl LadderPlan {
    pub fn full() -> Self {
        Self {
            sizes: vec![(400, 300), (800, 600)],
            truth_samples_per_axis: 8,
            frames: 30,
        }
    }

    pub fn quick() -> Self {
        Self {
            sizes: vec![(80, 60), (160, 120)],
            truth_samples_per_axis: 8,
            frames: 3,
        }
    }
}

/// Error of one image against the reference, over all channels of the pixels considered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    pub rmse: f64,
    /// 20·log10(1 / RMSE), with 1 the full range; infinite for identical images.
    pub psnr_db: f64,
    pub max_abs: f64,
    /// Pixels with any channel off by more than one 8-bit level.
    pub share_over_one_level: f64,
}

/// An 8-bit image as 0..=1 floats, the form [`ErrorStats::between`] compares with the
/// reference's pixels.
pub fn unit_rgb(image: &image::RgbaImage) -> Vec<[f64; 3]> {
    image
        .pixels()
        .map(|p| [0, 1, 2].map(|c| f64::from(p.0[c]) / 255.0))
        .collect()
}

impl ErrorStats {
    /// Compares `image` with `truth` over the pixels `include` accepts.
    pub fn between(
        image: &[[f64; 3]],
        truth: &ReferenceImage,
        include: impl Fn(usize) -> bool,
    ) -> Self {
        let (mut squared, mut max_abs, mut over, mut count) = (0.0, 0.0f64, 0usize, 0usize);
        for (i, (pixel, expected)) in image.iter().zip(&truth.pixels).enumerate() {
            if !include(i) {
                continue;
            }
            let mut off = false;
            for c in 0..3 {
                let e = (pixel[c] - expected[c]).abs();
                squared += e * e;
                max_abs = max_abs.max(e);
                off |= e > 1.0 / 255.0 + 1e-9;
            }
            over += usize::from(off);
            count += 1;
        }
        let rmse = (squared / (3 * count.max(1)) as f64).sqrt();
        Self {
            rmse,
            psnr_db: -20.0 * rmse.log10(),
            max_abs,
            share_over_one_level: over as f64 / count.max(1) as f64,
        }
    }
}

/// ꟻLIP, NVIDIA's perceptual error (0: no visible difference, 1: the most), over the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flip {
    pub mean: f64,
    /// 99 of every 100 pixels are at most this far off.
    pub p99: f64,
}

impl Flip {
    /// The image against the reference, both as 8-bit display values; also the error map in
    /// ꟻLIP's magma colours.
    fn between(image: &[[f64; 3]], truth: &ReferenceImage) -> (Self, image::RgbImage) {
        let eight_bit = |pixels: &[[f64; 3]]| -> Vec<u8> {
            pixels
                .iter()
                .flat_map(|p| p.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8))
                .collect()
        };
        let (w, h) = (truth.width, truth.height);
        let reference = nv_flip::FlipImageRgb8::with_data(w, h, &eight_bit(&truth.pixels));
        let test = nv_flip::FlipImageRgb8::with_data(w, h, &eight_bit(image));
        let map = nv_flip::flip(reference, test, nv_flip::DEFAULT_PIXELS_PER_DEGREE);
        let mut pool = nv_flip::FlipPool::from_image(&map);
        let flip = Self {
            mean: f64::from(pool.mean()),
            p99: f64::from(pool.get_percentile(0.99, false)),
        };
        let coloured = map.apply_color_lut(&nv_flip::magma_lut()).to_vec();
        let picture = image::RgbImage::from_raw(w, h, coloured)
            .expect("the error map is as large as the images");
        (flip, picture)
    }
}

/// What a rung's numbers say, in a word.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Masked PSNR of 50 dB or more and a mean ꟻLIP under 0.02 (what wgpu's shadow example is
    /// held to against its golden image). Like with like: 50 dB is an RMSE of 0.8 of a level,
    /// which an 8-bit image can reach against the rounded reference, as it could not if
    /// rounding's own 59 dB were in the count.
    MatchesTheReference,
    /// A mean ꟻLIP under 0.04 (what wgpu's other examples are held to).
    MinorDifferences,
    VisibleDifferences,
}

impl Verdict {
    pub fn of(rung: &Rung) -> Self {
        if rung.edges_masked.psnr_db >= 50.0 && rung.flip.mean < 0.02 {
            Verdict::MatchesTheReference
        } else if rung.flip.mean < 0.04 {
            Verdict::MinorDifferences
        } else {
            Verdict::VisibleDifferences
        }
    }

    fn describe(self) -> &'static str {
        match self {
            Verdict::MatchesTheReference => "matches the reference",
            Verdict::MinorDifferences => "minor differences",
            Verdict::VisibleDifferences => "visible differences",
        }
    }
}

/// One rung of the ladder.
#[derive(Clone, Debug, PartialEq)]
pub struct Rung {
    pub renderer: String,
    pub size: (u32, u32),
    pub setting: String,
    /// Every timed frame, in milliseconds, sorted.
    pub times_ms: Vec<f64>,
    /// For an 8-bit image, compared with the reference rounded to 8 bits (like with like): what
    /// rounding alone would cost it against the unrounded reference. `None` for a float image,
    /// compared with the unrounded reference.
    pub eight_bit_floor: Option<EightBitFloor>,
    pub whole: ErrorStats,
    pub edges_masked: ErrorStats,
    pub flip: Flip,
}

/// The PSNR of the reference rounded to 8 bits against itself unrounded, over all pixels and off
/// the silhouettes: the most an exact 8-bit image could score against the unrounded reference
/// (about 59 dB: rounding's RMSE is 1/sqrt(12) of a level).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EightBitFloor {
    pub whole_db: f64,
    pub masked_db: f64,
}

/// `truth` as an 8-bit target would hold it: each channel rounded to a level.
fn rounded_to_eight_bits(truth: &ReferenceImage) -> ReferenceImage {
    ReferenceImage {
        pixels: truth
            .pixels
            .iter()
            .map(|p| p.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() / 255.0))
            .collect(),
        ..truth.clone()
    }
}

impl Rung {
    pub fn median_ms(&self) -> f64 {
        self.times_ms[self.times_ms.len() / 2]
    }

    /// The fastest and slowest frames.
    pub fn spread_ms(&self) -> (f64, f64) {
        (self.times_ms[0], self.times_ms[self.times_ms.len() - 1])
    }
}

/// Every rung, and the ꟻLIP error map of the one that looks worst.
pub struct Ladder {
    pub rungs: Vec<Rung>,
    pub worst_flip_map: Option<(String, image::RgbImage)>,
}

/// Renders the scene on the GPU at every setting and on the reference at 1, 4 and 16 samples
/// per pixel, each size against a reference of `truth_samples_per_axis`² samples.
pub fn error_ladder(scene: &LoadedScene, plan: &LadderPlan) -> Result<Ladder, RenderError> {
    let mut rungs = Vec::new();
    let mut worst: Option<(f64, String, image::RgbImage)> = None;
    // One device for every renderer of the ladder: making one costs more than a small frame.
    let gpu = Gpu::headless()?;
    for &size in &plan.sizes {
        let mut truth_world =
            SceneRenderer::new(gpu.clone(), scene, RenderSettings::sized(size.0, size.1, 1))?;
        truth_world.render()?;
        let truth = render_reference(
            &mut truth_world.world,
            ReferenceSettings {
                width: size.0,
                height: size.1,
                samples_per_axis: plan.truth_samples_per_axis,
            },
        );
        let on_the_gpu = gpu_rungs(&gpu, scene, size, plan.frames, &truth)?;
        let on_the_reference = reference_rungs(&mut truth_world.world, size, &truth);
        for (rung, map) in on_the_gpu.into_iter().chain(on_the_reference) {
            if worst
                .as_ref()
                .is_none_or(|(mean, _, _)| rung.flip.mean > *mean)
            {
                let label = format!(
                    "{} {}x{} {}",
                    rung.renderer, rung.size.0, rung.size.1, rung.setting
                );
                worst = Some((rung.flip.mean, label, map));
            }
            rungs.push(rung);
        }
    }
    Ok(Ladder {
        rungs,
        worst_flip_map: worst.map(|(_, label, map)| (label, map)),
    })
}

/// The GPU's rungs at `size`, each with its ꟻLIP error map: per-fragment and per-vertex
/// lighting at 1 and 4 samples, each 8-bit image against `truth` rounded to 8 bits.
fn gpu_rungs(
    gpu: &Gpu,
    scene: &LoadedScene,
    size: (u32, u32),
    frames: usize,
    truth: &ReferenceImage,
) -> Result<Vec<(Rung, image::RgbImage)>, RenderError> {
    let masked = |i: usize| !truth.edges[i];
    let truth_in_eight_bits = rounded_to_eight_bits(truth);
    let floor = EightBitFloor {
        whole_db: ErrorStats::between(&truth_in_eight_bits.pixels, truth, |_| true).psnr_db,
        masked_db: ErrorStats::between(&truth_in_eight_bits.pixels, truth, masked).psnr_db,
    };
    let mut measured = Vec::new();
    for lighting in [Lighting::PerFragment, Lighting::PerVertex] {
        for msaa in [1, 4] {
            // Isotropic, as the reference filters.
            let settings = RenderSettings {
                lighting,
                anisotropic: false,
                ..RenderSettings::sized(size.0, size.1, msaa)
            };
            let mut renderer = SceneRenderer::new(gpu.clone(), scene, settings)?;
            for _ in 0..3 {
                renderer.render()?;
            }
            let (times, clock) = timed_frames(&mut renderer, frames)?;
            let image = unit_rgb(&renderer.render()?);
            let lighting_name = match lighting {
                Lighting::PerFragment => "per-fragment",
                Lighting::PerVertex => "per-vertex",
            };
            let (flip, map) = Flip::between(&image, truth);
            let rung = Rung {
                renderer: format!("GPU ({}; {clock})", renderer.gpu.describe()),
                size,
                setting: format!("MSAA {msaa}, {lighting_name}"),
                times_ms: sorted_ms(times),
                eight_bit_floor: Some(floor),
                whole: ErrorStats::between(&image, &truth_in_eight_bits, |_| true),
                edges_masked: ErrorStats::between(&image, &truth_in_eight_bits, masked),
                flip,
            };
            measured.push((rung, map));
        }
    }
    Ok(measured)
}

/// `frames` frames of `renderer`, each waited for, and the clock that timed them: the GPU's
/// timestamps where it has them, the wall's where not.
fn timed_frames(
    renderer: &mut SceneRenderer,
    frames: usize,
) -> Result<(Vec<Duration>, &'static str), RenderError> {
    let mut times = Vec::with_capacity(frames);
    let mut clock = "wall";
    for _ in 0..frames {
        let timing = renderer.draw_and_wait()?;
        times.push(match timing.gpu {
            Some(gpu) => {
                clock = "GPU timestamps";
                gpu
            }
            None => timing.wall,
        });
    }
    Ok((times, clock))
}

/// The reference's own rungs at `size`, each with its ꟻLIP error map: 1, 4 and 16 samples per
/// pixel, each rendered from `world` three times, its float image against `truth` unrounded.
fn reference_rungs(
    world: &mut World,
    size: (u32, u32),
    truth: &ReferenceImage,
) -> Vec<(Rung, image::RgbImage)> {
    let masked = |i: usize| !truth.edges[i];
    let mut measured = Vec::new();
    for samples_per_axis in [1, 2, 4] {
        let settings = ReferenceSettings {
            width: size.0,
            height: size.1,
            samples_per_axis,
        };
        let mut times = Vec::new();
        let mut image = None;
        for _ in 0..3 {
            let started = Instant::now();
            image = Some(render_reference(world, settings));
            times.push(started.elapsed());
        }
        let image = image.expect("rendered three times");
        let (flip, map) = Flip::between(&image.pixels, truth);
        let rung = Rung {
            renderer: "reference (f64 CPU)".into(),
            size,
            setting: format!("{} spp", samples_per_axis * samples_per_axis),
            times_ms: sorted_ms(times),
            eight_bit_floor: None,
            whole: ErrorStats::between(&image.pixels, truth, |_| true),
            edges_masked: ErrorStats::between(&image.pixels, truth, masked),
            flip,
        };
        measured.push((rung, map));
    }
    measured
}

fn sorted_ms(times: Vec<Duration>) -> Vec<f64> {
    let mut ms: Vec<f64> = times.iter().map(|t| t.as_secs_f64() * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    ms
}

fn db(value: f64) -> String {
    if value.is_finite() {
        format!("{value:.1}")
    } else {
        "∞".into()
    }
}

pub fn ladder_markdown(rungs: &[Rung], truth_samples_per_axis: u32) -> String {
    let mut out = format!(
        "Error against run time: every image against the f64 reference at {} samples per pixel.\n\
         PSNR and RMSE over all pixels, then with silhouette pixels masked out; ꟻLIP (perceptual,\n\
         0 = no visible difference) over all pixels. Times: median, and fastest to slowest frame.\n\
         Like is compared with like: the GPU's 8-bit images with the reference rounded to 8 bits,\n\
         the reference's own float images with it unrounded. The 8-bit floor beside each PSNR is\n\
         what rounding alone costs against the unrounded reference, the most an 8-bit image could\n\
         score were it compared so (— for a float image).\n\n\
         | renderer | size | setting | median ms | min–max ms | RMSE | PSNR dB | 8-bit floor dB | max abs | > 1/255 | masked RMSE | masked PSNR dB | masked 8-bit floor dB | masked max abs | masked > 1/255 | ꟻLIP mean | ꟻLIP p99 | verdict |\n\
         | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n",
        truth_samples_per_axis * truth_samples_per_axis
    );
    for r in rungs {
        let (fastest, slowest) = r.spread_ms();
        let _ = writeln!(
            out,
            "| {} | {}x{} | {} | {:.2} | {:.2}–{:.2} | {:.5} | {} | {} | {:.4} | {:.2} % | {:.5} | {} | {} | {:.4} | {:.2} % | {:.4} | {:.4} | {} |",
            r.renderer,
            r.size.0,
            r.size.1,
            r.setting,
            r.median_ms(),
            fastest,
            slowest,
            r.whole.rmse,
            db(r.whole.psnr_db),
            r.eight_bit_floor.map_or("—".into(), |f| db(f.whole_db)),
            r.whole.max_abs,
            100.0 * r.whole.share_over_one_level,
            r.edges_masked.rmse,
            db(r.edges_masked.psnr_db),
            r.eight_bit_floor.map_or("—".into(), |f| db(f.masked_db)),
            r.edges_masked.max_abs,
            100.0 * r.edges_masked.share_over_one_level,
            r.flip.mean,
            r.flip.p99,
            Verdict::of(r).describe(),
        );
    }
    out.push('\n');
    out.push_str(&verdicts(rungs));
    out
}

/// One line per setting: what it is worth, and the fastest way to match the reference.
pub fn verdicts(rungs: &[Rung]) -> String {
    let mut out = String::from("Verdicts:\n\n");
    for r in rungs {
        let _ = writeln!(
            out,
            "- {} {}x{} {}: {} ({} dB off silhouettes, ꟻLIP {:.4}) in {:.2} ms",
            r.renderer,
            r.size.0,
            r.size.1,
            r.setting,
            Verdict::of(r).describe(),
            db(r.edges_masked.psnr_db),
            r.flip.mean,
            r.median_ms()
        );
    }
    let sizes: std::collections::BTreeSet<(u32, u32)> = rungs.iter().map(|r| r.size).collect();
    for size in sizes {
        let fastest = rungs
            .iter()
            .filter(|r| r.size == size && Verdict::of(r) == Verdict::MatchesTheReference)
            .min_by(|a, b| a.median_ms().total_cmp(&b.median_ms()));
        let _ = match fastest {
            Some(r) => writeln!(
                out,
                "- at {}x{} the fastest setting that matches the reference: {} {} ({:.2} ms)",
                size.0,
                size.1,
                r.renderer,
                r.setting,
                r.median_ms()
            ),
            None => writeln!(
                out,
                "- at {}x{} no setting matches the reference",
                size.0, size.1
            ),
        };
    }
    out
}

pub fn ladder_csv(rungs: &[Rung]) -> String {
    let mut out = String::from(
        "renderer,width,height,setting,median_ms,min_ms,max_ms,rmse,psnr_db,eight_bit_floor_db,max_abs,share_over_one_level,masked_rmse,masked_psnr_db,masked_eight_bit_floor_db,masked_max_abs,masked_share_over_one_level,flip_mean,flip_p99\n",
    );
    for r in rungs {
        let (fastest, slowest) = r.spread_ms();
        let _ = writeln!(
            out,
            "\"{}\",{},{},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.renderer,
            r.size.0,
            r.size.1,
            r.setting,
            r.median_ms(),
            fastest,
            slowest,
            r.whole.rmse,
            r.whole.psnr_db,
            r.eight_bit_floor
                .map_or(String::new(), |f| f.whole_db.to_string()),
            r.whole.max_abs,
            r.whole.share_over_one_level,
            r.edges_masked.rmse,
            r.edges_masked.psnr_db,
            r.eight_bit_floor
                .map_or(String::new(), |f| f.masked_db.to_string()),
            r.edges_masked.max_abs,
            r.edges_masked.share_over_one_level,
            r.flip.mean,
            r.flip.p99,
        );
    }
    out
}

/// The drift table for every animated entity of the scene.
pub fn drift_markdown(scene: &LoadedScene) -> String {
    let mut world = crate::ecs::scene_world(scene);
    let animated = world.query::<&Animated>().iter(&world).count();
    let mut out = String::from(
        "Drift against run time: the pose the viewer's own clock and animation systems give every animated entity, after a pause and a spell at double speed, against each curve's closed form with its phase worked in integers.\n\n",
    );
    if animated == 0 {
        out.push_str("The scene has no animations.\n");
        return out;
    }
    out.push_str("| horizon | worst position error (relative) | worst rotation error (rad) | naive f32 time, position error |\n| --- | ---: | ---: | ---: |\n");
    for row in drift::animation_drift(scene) {
        let _ = writeln!(
            out,
            "| {} | {:.2e} | {:.2e} | {:.2e} |",
            row.horizon,
            row.worst_position_error,
            row.worst_rotation_error_radians,
            row.naive_f32_position_error
        );
    }
    out
}

/// The camera smoothing table.
pub fn smoothing_markdown() -> String {
    let mut out = String::from(
        "Camera smoothing for frame times from 0 to 10 s, 1 s of simulated time: the share of the way still to go against the closed form.\n\n\
         | frame time s | steps | remaining | closed form | overshoot | finite |\n| ---: | ---: | ---: | ---: | ---: | --- |\n",
    );
    for row in drift::camera_smoothing_stability() {
        let _ = writeln!(
            out,
            "| {} | {} | {:.6e} | {:.6e} | {:.1e} | {} |",
            row.dt,
            row.steps,
            row.remaining_after_one_second,
            row.closed_form,
            row.overshoot,
            row.finite
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth ramp of values between the levels, as a reference holds them.
    fn ramp() -> ReferenceImage {
        let (width, height) = (256, 64);
        ReferenceImage {
            width,
            height,
            pixels: (0..width * height)
                .map(|i| {
                    let t = f64::from(i) / f64::from(width * height);
                    [t, 1.0 - t, (t * 7.3).fract()]
                })
                .collect(),
            edges: vec![false; (width * height) as usize],
        }
    }

    #[test]
    fn an_exact_eight_bit_image_is_exact_like_with_like_and_at_the_floor_against_floats() {
        let truth = ramp();
        let exact = rounded_to_eight_bits(&truth);
        let like_with_like = ErrorStats::between(&exact.pixels, &exact, |_| true);
        assert!(like_with_like.psnr_db.is_infinite(), "{like_with_like:?}");
        // Rounding to a level costs an RMSE of 1/sqrt(12) of it: 20 log10(255 sqrt(12)) dB.
        let floor = ErrorStats::between(&exact.pixels, &truth, |_| true).psnr_db;
        let expected = 20.0 * (255.0 * 12f64.sqrt()).log10();
        assert!((floor - expected).abs() < 0.1, "{floor} vs {expected}");
    }
}
