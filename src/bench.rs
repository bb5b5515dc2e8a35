//! `phong bench`: measurements printed as tables, each next to a baseline taken in the same run
//! on the same machine, so the figures read as ratios rather than absolute promises.
//!
//! Owns the measuring loops; the work measured is the engine's own (the real file watcher, the
//! reloader, the renderer).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;

use crate::assets::source::FileKind;
use crate::reload::{ReloadOutcome, Reloader};
use crate::render::{Gpu, RenderSettings, SceneRenderer};

/// Latencies of one kind of edit, in milliseconds.
struct Series {
    name: String,
    samples: Vec<f64>,
}

impl Series {
    fn percentile(&self, p: f64) -> f64 {
        let mut sorted = self.samples.clone();
        sorted.sort_by(f64::total_cmp);
        let rank = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
        sorted[rank]
    }
}

/// Reload latency: for each edit, the time from the file write to the first frame that shows
/// it (the frame's pixels read back, so the GPU has finished). The baseline is the same frame
/// with no edit. `obj` is the mesh to load (the built-in Cornell box when `None`); its folder's
/// files are copied to a temp folder, which the real watcher then watches.
pub fn reload_latency(obj: Option<&Path>, edits: usize) -> anyhow::Result<String> {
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
    let scene = |preset: &str| {
        format!(
            "Scene(camera: (eye: (0, 1, 4), target: (0, 1, 0)), lights: [Point(position: (0, 1.5, 1))],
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
    let triangles: usize = reloader
        .scene()
        .map(|s| {
            s.objects
                .iter()
                .flat_map(|o| &o.parts)
                .map(|p| p.mesh.triangle_count())
                .sum()
        })
        .unwrap_or(0);
    let settings = RenderSettings::sized(800, 600, 4);
    let mut renderer = SceneRenderer::with_world(gpu, world, settings)?;
    renderer.render()?;

    let mut baseline = Series {
        name: "frame, no edit (baseline)".into(),
        samples: Vec::new(),
    };
    for _ in 0..edits {
        let started = Instant::now();
        renderer.render()?;
        baseline.samples.push(ms(started.elapsed()));
    }
    let mut scene_edits = Series {
        name: "scene file: material edit".into(),
        samples: Vec::new(),
    };
    for i in 0..edits {
        let started = Instant::now();
        std::fs::write(&scene_path, scene(if i % 2 == 0 { "ruby" } else { "gold" }))?;
        wait_applied(&mut reloader, &mut renderer.world)?;
        renderer.render()?;
        scene_edits.samples.push(ms(started.elapsed()));
    }
    let mut obj_edits = Series {
        name: "OBJ file: edit, parsed again".into(),
        samples: Vec::new(),
    };
    let obj_path = dir.path().join(&obj_name);
    let obj_text = std::fs::read_to_string(&obj_path)?;
    for i in 0..edits {
        let started = Instant::now();
        std::fs::write(&obj_path, format!("{obj_text}\n# edit {i}\n"))?;
        wait_applied(&mut reloader, &mut renderer.world)?;
        renderer.render()?;
        obj_edits.samples.push(ms(started.elapsed()));
    }

    let mut table = format!(
        "reload latency: {} ({triangles} triangles), 800x600 4x MSAA on {}\n\
         first load {:.1} ms; watcher debounce {} ms is part of every edit below\n\n\
         | what | n | p50 ms | p95 ms | p50 / baseline |\n| --- | ---: | ---: | ---: | ---: |\n",
        shown,
        renderer.gpu.describe(),
        ms(first_load),
        crate::reload::DEBOUNCE.as_millis(),
    );
    let base = baseline.percentile(50.0);
    for series in [&baseline, &scene_edits, &obj_edits] {
        let _ = writeln!(
            table,
            "| {} | {} | {:.1} | {:.1} | {:.1} |",
            series.name,
            series.samples.len(),
            series.percentile(50.0),
            series.percentile(95.0),
            series.percentile(50.0) / base
        );
    }
    Ok(table)
}

fn ms(duration: Duration) -> f64 {
    duration.as_secs_f64() * 1e3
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
    let folder = obj.parent().unwrap_or(Path::new("."));
    for entry in std::fs::read_dir(folder)? {
        let path = entry?.path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap_or_default()))?;
        }
    }
    Ok(PathBuf::from(obj.file_name().unwrap_or_default()))
}

/// OBJ reading: for each file, and a generated OBJ of `triangles` triangles, the engine's whole
/// OBJ path (read, parse, parts, normals, the vertex and index arrays the GPU takes) against
/// bare `tobj::load_obj` (triangulated, single-indexed) plus building the same arrays, in this
/// process, the best of three runs each, taken in turns.
pub fn obj_loading(files: &[PathBuf], triangles: usize) -> anyhow::Result<String> {
    let dir = tempfile::tempdir()?;
    let generated = dir.path().join("generated.obj");
    std::fs::write(&generated, generated_obj(triangles))?;
    let mut out = String::from(
        "| file | MB | triangles | engine ms | engine MB/s | tobj ms | tobj MB/s | engine / tobj |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for path in files.iter().chain([&generated]) {
        let megabytes = std::fs::metadata(path)?.len() as f64 / 1e6;
        let (mut engine, mut baseline) = (Duration::MAX, Duration::MAX);
        let mut triangle_count = 0;
        for _ in 0..3 {
            let started = Instant::now();
            let bytes = std::fs::read(path)?;
            let obj = crate::assets::obj::parse_obj(&bytes, path, crate::scene::Groups::Auto)
                .map_err(|e| anyhow::anyhow!("{e}"))?;
            engine = engine.min(started.elapsed());
            triangle_count = obj.parts.iter().map(|p| p.mesh.triangle_count()).sum();
            drop(obj);
            let started = Instant::now();
            let meshes = tobj_meshes(path)?;
            baseline = baseline.min(started.elapsed());
            drop(meshes);
        }
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let _ = writeln!(
            out,
            "| {} | {megabytes:.1} | {triangle_count} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} |",
            path.file_name().unwrap_or_default().to_string_lossy(),
            ms(engine),
            megabytes / engine.as_secs_f64(),
            ms(baseline),
            megabytes / baseline.as_secs_f64(),
            engine.as_secs_f64() / baseline.as_secs_f64()
        );
    }
    Ok(out)
}

/// The baseline: tobj's reading and the vertex build every renderer needs after it.
fn tobj_meshes(path: &Path) -> anyhow::Result<Vec<crate::core::mesh::MeshData>> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &options)?;
    Ok(models
        .into_iter()
        .map(|model| {
            let mesh = model.mesh;
            let vertices = (0..mesh.positions.len() / 3)
                .map(|i| crate::core::mesh::Vertex {
                    position: [0, 1, 2].map(|c| mesh.positions[3 * i + c]),
                    normal: if mesh.normals.is_empty() {
                        [0.0, 0.0, 1.0]
                    } else {
                        [0, 1, 2].map(|c| mesh.normals[3 * i + c])
                    },
                    uv: if mesh.texcoords.is_empty() {
                        [0.0; 2]
                    } else {
                        [mesh.texcoords[2 * i], 1.0 - mesh.texcoords[2 * i + 1]]
                    },
                })
                .collect();
            crate::core::mesh::MeshData {
                vertices,
                indices: mesh.indices,
                has_uvs: !mesh.texcoords.is_empty(),
            }
        })
        .collect())
}

/// A deterministic OBJ of at least `triangles` triangles (the smallest square grid of quads
/// holding them): a wavy grid, with texture coordinates and normals on every corner, in a few
/// groups, as exporters write them.
pub fn generated_obj(triangles: usize) -> String {
    let side = (((triangles / 2) as f64).sqrt().ceil() as usize).max(1);
    let mut obj = String::with_capacity(side * side * 120);
    obj.push_str("# generated by phong bench load\n");
    for y in 0..=side {
        for x in 0..=side {
            let (u, v) = (x as f64 / side as f64, y as f64 / side as f64);
            let height = 0.05 * (u * 37.0).sin() * (v * 23.0).cos();
            let _ = writeln!(obj, "v {u:.6} {height:.6} {v:.6}");
            let _ = writeln!(obj, "vt {u:.6} {v:.6}");
            let _ = writeln!(obj, "vn {:.6} 1 {:.6}", -height, height);
        }
    }
    let rows_per_group = side.div_ceil(4);
    for y in 0..side {
        if y % rows_per_group == 0 {
            let _ = writeln!(obj, "g band{}", y / rows_per_group);
        }
        for x in 0..side {
            let at = |x: usize, y: usize| y * (side + 1) + x + 1;
            let corners = [at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1)];
            let _ = writeln!(
                obj,
                "f {0}/{0}/{0} {1}/{1}/{1} {2}/{2}/{2} {3}/{3}/{3}",
                corners[0], corners[1], corners[2], corners[3]
            );
        }
    }
    obj
}
