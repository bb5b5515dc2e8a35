//! OBJ reading: the engine's OBJ path against bare tobj.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use glam::Vec3;

use super::heap::heap_during;
use super::ms;
use crate::assets::obj::{self, ReadOptions};
use crate::assets::source::{self, FileKind};
use crate::core::mesh::{MeshData, Vertex};

/// OBJ reading: for each file, and a generated OBJ of `triangles` triangles, the engine's whole
/// OBJ path (read, parse, parts, normals, the vertex and index arrays the GPU takes) against
/// bare tobj (`load_obj_buf`, triangulated, single-indexed, no MTL read) plus building the same
/// arrays, in this process, the best of three runs each (or of half a second's), taken in turns.
pub fn obj_loading(files: &[PathBuf], triangles: usize) -> anyhow::Result<String> {
    let dir = tempfile::tempdir()?;
    let generated = dir.path().join("generated.obj");
    std::fs::write(&generated, generated_obj(triangles))?;
    let mut out = String::from(
        "OBJ reading: the engine's whole OBJ path (read, parse, parts, normals, vertex arrays)\n\
         against tobj::load_obj_buf (triangulate, single_index, no MTL) plus the same vertex build; best of\n\
         3 runs each, or of half a second's, for time, the heap held at the peak for memory\n\n\
         | file | MB | triangles | engine ms | engine MB/s | tobj ms | tobj MB/s | engine / tobj | engine heap MB | tobj heap MB | heap ratio |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
    );
    for path in files.iter().chain([&generated]) {
        let megabytes = std::fs::metadata(path)?.len() as f64 / 1e6;
        let (mut engine, mut baseline) = (Duration::MAX, Duration::MAX);
        let (mut engine_heap, mut baseline_heap) = (None, None);
        let mut triangle_count = 0;
        // Best of 3, or of as many as half a second of both readers takes: a 2 MB file read in
        // 15 ms is otherwise at the mercy of one scheduler hiccup on a shared machine.
        let measuring = Instant::now();
        let mut runs = 0;
        while runs < 3 || (measuring.elapsed() < Duration::from_millis(500) && runs < 50) {
            runs += 1;
            let started = Instant::now();
            let (obj, heap) = heap_during(|| -> anyhow::Result<_> {
                let mut source = source::open(path, FileKind::Obj)?;
                let size = source.len();
                obj::read_obj(&mut source, size, path, ReadOptions::default(), None)
                    .map_err(|e| anyhow::anyhow!("{e}"))
            });
            let obj = obj?;
            engine = engine.min(started.elapsed());
            engine_heap = heap.map(|h| h.peak_bytes as f64 / 1e6);
            triangle_count = obj.parts.iter().map(|p| p.mesh.triangle_count()).sum();
            drop(obj);
            let started = Instant::now();
            let (meshes, heap) = heap_during(|| tobj_meshes(path));
            let meshes = meshes?;
            baseline = baseline.min(started.elapsed());
            baseline_heap = heap.map(|h| h.peak_bytes as f64 / 1e6);
            drop(meshes);
        }
        let heap = |mb: Option<f64>| mb.map_or("—".to_string(), |mb| format!("{mb:.0}"));
        let heap_ratio = match (engine_heap, baseline_heap) {
            (Some(engine), Some(baseline)) => format!("{:.2}", engine / baseline),
            _ => "—".to_string(),
        };
        let _ = writeln!(
            out,
            "| {} | {megabytes:.1} | {triangle_count} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} | {} | {} | {heap_ratio} |",
            path.file_name().unwrap_or_default().to_string_lossy(),
            ms(engine),
            megabytes / engine.as_secs_f64(),
            ms(baseline),
            megabytes / baseline.as_secs_f64(),
            engine.as_secs_f64() / baseline.as_secs_f64(),
            heap(engine_heap),
            heap(baseline_heap),
        );
    }
    Ok(out)
}

/// The baseline: tobj's reading and the vertex build every renderer needs after it. A mesh
/// without normals is lit flat, as the engine lights it: each triangle's corners get its own
/// vertices and its normal.
fn tobj_meshes(path: &Path) -> anyhow::Result<Vec<MeshData>> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    // No MTL file is read, as the engine's OBJ path measured beside it reads none (the loader
    // does, apart); tobj's MTL reader would also panic on a one-value colour such as `Kd 0.5`.
    let mut reader = std::io::BufReader::new(std::fs::File::open(path)?);
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })?;
    Ok(models
        .into_iter()
        .map(|model| {
            let mesh = model.mesh;
            let position = |i: usize| [0, 1, 2].map(|c| mesh.positions[3 * i + c]);
            // tobj leaves out the coordinates of corners without them, so a mesh of faces with
            // and without is short of some.
            let uv = |i: usize| match mesh.texcoords.get(2 * i..2 * i + 2) {
                Some(&[u, v]) => [u, 1.0 - v],
                _ => [0.0; 2],
            };
            let has_uvs = !mesh.texcoords.is_empty();
            if mesh.normals.is_empty() {
                let mut vertices = Vec::with_capacity(mesh.indices.len());
                for triangle in mesh.indices.chunks_exact(3) {
                    let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(position(triangle[k] as usize)));
                    let normal = (b - a).cross(c - a).normalize_or_zero().to_array();
                    vertices.extend(triangle.iter().map(|&i| Vertex {
                        position: position(i as usize),
                        normal,
                        uv: uv(i as usize),
                    }));
                }
                let indices = (0..vertices.len() as u32).collect();
                return MeshData {
                    vertices,
                    indices,
                    has_uvs,
                    ..MeshData::default()
                };
            }
            let vertices = (0..mesh.positions.len() / 3)
                .map(|i| Vertex {
                    position: position(i),
                    normal: [0, 1, 2].map(|c| mesh.normals.get(3 * i + c).copied().unwrap_or(0.0)),
                    uv: uv(i),
                })
                .collect();
            MeshData {
                vertices,
                indices: mesh.indices,
                has_uvs,
                ..MeshData::default()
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
