//! Reload latency: file edit → change applied → frame drawn.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;

use super::{ms, percentile};
use crate::assets::source::FileKind;
use crate::reload::{ReloadOutcome, Reloader};
use crate::render::{Gpu, PhongRenderer, RenderSettings, SceneRenderer};

/// Latencies of one kind of edit, in milliseconds.
struct Series {
    name: String,
    samples: Vec<f64>,
}

impl Series {
    fn percentile(&self, p: f64) -> f64 {
        percentile(&self.samples, p)
    }
}

/// Reload latency: for each edit, the time from the file written to the World holding the
/// change and to the first frame that shows it (the frame's pixels read back, so the GPU has
/// finished). The baseline is the same frame with no edit. Then the frames a viewer draws while
/// an OBJ edit loads on the loader thread: the slowest of each edit against the baseline, whose
/// largest is the slowest frame of the whole run. `obj` is the mesh to load (the built-in
/// Cornell box when `None`), seen by the camera a bare model opens with; its folder's files are
/// copied to a temp folder, which the real watcher then watches.
pub fn reload_latency(
    obj: Option<&Path>,
    edits: usize,
    texture: TextureEdits,
) -> anyhow::Result<String> {
    let dir = tempfile::tempdir()?;
    let (obj_name, shown) = match obj {
        Some(obj) => (
            copy_folder_files(obj, dir.path())?,
            obj.display().to_string(),
        ),
        None => (
            copy_builtin_cornell_box(dir.path())?,
            "built-in Cornell box".to_string(),
        ),
    };
    let scene_path = dir.path().join("scene.ron");
    let (camera, eye) = framing_camera(&dir.path().join(&obj_name))?;
    let scene = |preset: &str| {
        format!(
            "Scene(camera: {camera}, lights: [Point(position: {eye})],
                objects: [(obj: {obj_name:?}, material: Preset({preset:?}))])"
        )
    };
    std::fs::write(&scene_path, scene("gold"))?;

    let mut world = World::new();
    let load_started = Instant::now();
    let gpu = Gpu::headless()?;
    let mut reloader = Reloader::start(&scene_path, gpu.asset_limits(), &mut world, || {});
    let first_load = load_started.elapsed();
    if let Some(problems) = reloader.error() {
        anyhow::bail!("{problems}");
    }
    let triangles = reloader.scene().map_or(0, |s| s.triangle_count());
    let settings = RenderSettings::sized(800, 600, 4);
    let mut renderer = SceneRenderer::with_world(gpu, world, settings)?;
    renderer.render()?;

    let baseline = unedited_frames(&mut renderer, edits)?;
    let [scene_applied, scene_edits] = edit_latencies(
        "scene file: material edit",
        edits,
        &mut reloader,
        &mut renderer,
        |i| std::fs::write(&scene_path, scene(if i % 2 == 0 { "ruby" } else { "gold" })),
    )?;
    let obj_path = dir.path().join(&obj_name);
    let obj_text = std::fs::read_to_string(&obj_path)?;
    let [obj_applied, obj_edits] = edit_latencies(
        "OBJ file: edit, parsed again",
        edits,
        &mut reloader,
        &mut renderer,
        |i| std::fs::write(&obj_path, format!("{obj_text}\n# edit {i}\n")),
    )?;

    let [frames_meanwhile, applying_frames, streaming_frames] = frames_while_loading(
        [
            "frame while the OBJ is parsed again",
            "the frame that applies the parsed OBJ",
            "frame while its images are streamed",
        ],
        edits,
        &mut reloader,
        &mut renderer,
        |i| std::fs::write(&obj_path, format!("{obj_text}\n# drawn meanwhile {i}\n")),
    )?;

    let mut table = format!(
        "reload latency: {} ({triangles} triangles), 800x600 4x MSAA on {}\n\
         first load {:.1} ms; each edit is timed from its file written, and the watcher's {} ms \
         debounce is part of it; both ratios divide by the baseline's p50\n\n\
         | what | n | p50 ms | p95 ms | max ms | p50 / baseline | max / baseline |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        shown,
        renderer.gpu.describe(),
        ms(first_load),
        crate::reload::DEBOUNCE.as_millis(),
    );
    write_rows(
        &mut table,
        &baseline,
        &[
            &scene_applied,
            &scene_edits,
            &obj_applied,
            &obj_edits,
            &frames_meanwhile,
            &applying_frames,
            &streaming_frames,
        ],
    );
    table.push('\n');
    table.push_str(&texture_edits(texture)?);
    Ok(table)
}

/// The texture edits `reload_latency` ends with: the side of the texture in pixels, and how
/// many times it is written again.
#[derive(Clone, Copy, Debug)]
pub struct TextureEdits {
    pub side: u32,
    pub edits: usize,
}

/// A hot reload of a large texture: the frames a viewer draws while a `side`² PNG on a quad
/// loads again on the loader thread (read, decoded and averaged down there), the slowest of
/// each edit, the frame that applies it and the slowest of those that stream it to the GPU,
/// against the frame with no edit.
fn texture_edits(TextureEdits { side, edits }: TextureEdits) -> anyhow::Result<String> {
    let dir = tempfile::tempdir()?;
    let path = |name: &str| dir.path().join(name);
    std::fs::write(
        path("quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         usemtl m\nf 1/1 2/2 3/3 4/4\n",
    )?;
    std::fs::write(path("quad.mtl"), "newmtl m\nKd 1 1 1\nmap_Kd map.png\n")?;
    std::fs::write(
        path("scene.ron"),
        "Scene(camera: (eye: (0, 0, 2.5), target: (0, 0, 0)), color: Srgb,
            lights: [Point(position: (0, 1, 2))], objects: [(obj: \"quad.obj\")])",
    )?;
    // Two versions, encoded once: each edit writes the one not there.
    let encoded = |version: u32| {
        let image = image::RgbaImage::from_fn(side, side, |x, y| {
            let v = ((x ^ y) >> (version + 2)) as u8;
            image::Rgba([v, (x >> 5) as u8, (y >> 5) as u8, 255])
        });
        let mut png = Vec::new();
        image::ImageEncoder::write_image(
            image::codecs::png::PngEncoder::new_with_quality(
                &mut png,
                image::codecs::png::CompressionType::Fast,
                image::codecs::png::FilterType::Adaptive,
            ),
            &image,
            side,
            side,
            image::ExtendedColorType::Rgba8,
        )
        .map(|()| png)
    };
    let versions = [encoded(0)?, encoded(1)?];
    std::fs::write(path("map.png"), &versions[0])?;

    let mut world = World::new();
    let gpu = Gpu::headless()?;
    let scene_path = path("scene.ron");
    let mut reloader = Reloader::start(&scene_path, gpu.asset_limits(), &mut world, || {});
    if let Some(problems) = reloader.error() {
        anyhow::bail!("{problems}");
    }
    let mut renderer = SceneRenderer::with_world(gpu, world, RenderSettings::sized(800, 600, 4))?;
    renderer.render()?;
    let baseline = unedited_frames(&mut renderer, edits)?;
    let [frames_meanwhile, applying_frames, streaming_frames] = frames_while_loading(
        [
            "frame while the texture is read again",
            "the frame that applies the new texture",
            "frame while it is streamed, the old one drawn",
        ],
        edits,
        &mut reloader,
        &mut renderer,
        |i| std::fs::write(path("map.png"), &versions[(i + 1) % 2]),
    )?;
    let mut table = format!(
        "texture edits: a {side}x{side} PNG on a quad, 800x600 4x MSAA\n\n\
         | what | n | p50 ms | p95 ms | max ms | p50 / baseline | max / baseline |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: |\n"
    );
    write_rows(
        &mut table,
        &baseline,
        &[&frames_meanwhile, &applying_frames, &streaming_frames],
    );
    Ok(table)
}

/// `frames` frames drawn with no edit, each read back: the baseline every ratio divides by.
fn unedited_frames(renderer: &mut SceneRenderer, frames: usize) -> anyhow::Result<Series> {
    let mut baseline = Series {
        name: "frame, no edit (baseline)".into(),
        samples: Vec::new(),
    };
    for _ in 0..frames {
        let started = Instant::now();
        renderer.render()?;
        baseline.samples.push(ms(started.elapsed()));
    }
    Ok(baseline)
}

/// The viewer's loop while a load runs on the loader thread, for each of `edits` edits made by
/// `edit(i)`: apply what finished, draw. The slowest frame drawn before the load is applied, the
/// frame that applies it, and the slowest of the frames after it that stream its images (none
/// where it brings none), named by `names`.
fn frames_while_loading(
    [meanwhile, applying, streaming]: [&str; 3],
    edits: usize,
    reloader: &mut Reloader,
    renderer: &mut SceneRenderer,
    mut edit: impl FnMut(usize) -> std::io::Result<()>,
) -> anyhow::Result<[Series; 3]> {
    let mut frames_meanwhile = Series {
        name: format!("{meanwhile} (slowest of each edit)"),
        samples: Vec::new(),
    };
    let mut applying_frames = Series {
        name: applying.into(),
        samples: Vec::new(),
    };
    let mut streaming_frames = Series {
        name: streaming.into(),
        samples: Vec::new(),
    };
    let (mut streamed, mut edits_streamed) = (0, 0);
    for i in 0..edits {
        edit(i)?;
        let deadline = Instant::now() + Duration::from_secs(30);
        let mut slowest: f64 = 0.0;
        loop {
            let started = Instant::now();
            let outcomes = reloader.poll(&mut renderer.world);
            renderer.render()?;
            let took = ms(started.elapsed());
            if let Some(ReloadOutcome::Failed(problems)) = outcomes
                .iter()
                .find(|o| matches!(o, ReloadOutcome::Failed(_)))
            {
                anyhow::bail!("{problems}");
            }
            if outcomes
                .iter()
                .any(|o| matches!(o, ReloadOutcome::Applied { .. }))
            {
                applying_frames.samples.push(took);
                let frames = stream_uploads(renderer)?;
                streamed += frames.len();
                edits_streamed += usize::from(!frames.is_empty());
                streaming_frames
                    .samples
                    .extend(frames.into_iter().reduce(f64::max));
                break;
            }
            slowest = slowest.max(took);
            if Instant::now() > deadline {
                anyhow::bail!("no reload within 30 s");
            }
        }
        frames_meanwhile.samples.push(slowest);
    }
    if edits_streamed > 0 {
        streaming_frames.name = format!(
            "{streaming} (slowest of each edit; {:.1} frames an edit)",
            streamed as f64 / edits_streamed as f64
        );
    }
    Ok([frames_meanwhile, applying_frames, streaming_frames])
}

/// Draws until no image is left to stream; each frame's milliseconds.
fn stream_uploads(renderer: &mut SceneRenderer) -> anyhow::Result<Vec<f64>> {
    let mut frames = Vec::new();
    while renderer.world.resource::<PhongRenderer>().uploads_pending() {
        let started = Instant::now();
        renderer.render()?;
        frames.push(ms(started.elapsed()));
        if frames.len() > 10_000 {
            anyhow::bail!("an image still streams after 10,000 frames");
        }
    }
    Ok(frames)
}

/// A row for the baseline and one for each of `others`, both ratios against the baseline's p50.
/// A series with no samples (no image streamed after an OBJ edit) has no row.
fn write_rows(table: &mut String, baseline: &Series, others: &[&Series]) {
    let base = baseline.percentile(50.0);
    let others = others.iter().copied().filter(|s| !s.samples.is_empty());
    for series in std::iter::once(baseline).chain(others) {
        let _ = writeln!(
            table,
            "| {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.1} |",
            series.name,
            series.samples.len(),
            series.percentile(50.0),
            series.percentile(95.0),
            series.percentile(100.0),
            series.percentile(50.0) / base,
            series.percentile(100.0) / base
        );
    }
}

/// The camera a bare model opens with, seeing the whole of `obj`, as RON, and its eye, where
/// the light goes.
fn framing_camera(obj: &Path) -> anyhow::Result<(String, String)> {
    let model = crate::assets::load_scene(obj).map_err(|problems| anyhow::anyhow!("{problems}"))?;
    let camera = model.desc.camera;
    let triple = |v: [f64; 3]| format!("({}, {}, {})", v[0], v[1], v[2]);
    let eye = triple(camera.eye);
    Ok((
        format!(
            "(eye: {eye}, target: {}, near: {}, far: {})",
            triple(camera.target),
            camera.near,
            camera.far
        ),
        eye,
    ))
}

/// For each of `edits` edits, the milliseconds from the end of `edit(i)`'s file write (where an
/// editor's save ends: how long a large file takes to write is the editor's, not the reload's)
/// to the World holding the change, and to the first frame drawn after it: the part the reload
/// takes and the part the adapter's frame adds.
fn edit_latencies(
    what: &str,
    edits: usize,
    reloader: &mut Reloader,
    renderer: &mut SceneRenderer,
    mut edit: impl FnMut(usize) -> std::io::Result<()>,
) -> anyhow::Result<[Series; 2]> {
    let series = |stage: &str| Series {
        name: format!("{what}: write → {stage}"),
        samples: Vec::with_capacity(edits),
    };
    let (mut applied, mut drawn) = (series("in the World"), series("frame drawn"));
    for i in 0..edits {
        edit(i)?;
        let started = Instant::now();
        wait_applied(reloader, &mut renderer.world)?;
        applied.samples.push(ms(started.elapsed()));
        renderer.render()?;
        drawn.samples.push(ms(started.elapsed()));
    }
    Ok([applied, drawn])
}

fn wait_applied(reloader: &mut Reloader, world: &mut World) -> anyhow::Result<()> {
    let deadline = Instant::now() + Duration::from_secs(30);
    while let Some(left) = deadline.checked_duration_since(Instant::now()) {
        match reloader.wait(world, left) {
            Some(ReloadOutcome::Applied { .. }) => return Ok(()),
            Some(ReloadOutcome::Failed(problems)) => anyhow::bail!("{problems}"),
            None => {}
        }
    }
    anyhow::bail!("no reload within 30 s")
}

/// Writes the built-in Cornell box's OBJ and MTL into `to`; returns the OBJ's name.
fn copy_builtin_cornell_box(to: &Path) -> anyhow::Result<PathBuf> {
    let folder = Path::new(crate::assets::source::BUILTIN_ROOT).join("assets/cornell_box");
    for name in ["CornellBox-Original.obj", "CornellBox-Original.mtl"] {
        std::fs::write(
            to.join(name),
            crate::assets::source::read_bytes(&folder.join(name), FileKind::Obj)?,
        )?;
    }
    Ok(PathBuf::from("CornellBox-Original.obj"))
}

/// Copies the plain files beside `obj` (its MTL and textures) into `to`; returns the OBJ's name.
fn copy_folder_files(obj: &Path, to: &Path) -> anyhow::Result<PathBuf> {
    let folder = match obj.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let cannot_read = |e| anyhow::anyhow!("cannot read the folder {}: {e}", folder.display());
    for entry in std::fs::read_dir(folder).map_err(cannot_read)? {
        let path = entry.map_err(cannot_read)?.path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap_or_default()))
                .map_err(|e| anyhow::anyhow!("cannot copy {}: {e}", path.display()))?;
        }
    }
    Ok(PathBuf::from(obj.file_name().unwrap_or_default()))
}
