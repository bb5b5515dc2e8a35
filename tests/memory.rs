//! Reading an OBJ costs at most three times its bytes plus the mesh data it yields, at the peak,
//! whatever its shape, and read from its file it is never held whole: counted by an allocator
//! that keeps score, on files of many tiny faces (the case that once cost 55 times the file)
//! and of large shared-vertex polygons.

use std::path::Path;

use phong::assets::{obj, source};
use phong::bench::heap::{CountingAllocator, heap_during};
use phong::scene::Groups;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// The most bytes held at once while `work` ran, beyond what was held before it. The count is
/// the whole process's, so this file holds one test: nothing else allocates meanwhile.
fn peak_during<T>(work: impl FnOnce() -> T) -> (T, usize) {
    let (result, heap) = heap_during(work);
    (
        result,
        heap.expect("the counting allocator is installed")
            .peak_bytes,
    )
}

/// Peak memory over (file + mesh data), for one OBJ text.
fn cost_ratio(text: &str) -> f64 {
    let bytes = text.as_bytes().to_vec();
    let (file, peak) =
        peak_during(|| obj::parse_obj(&bytes, Path::new("m.obj"), Groups::Auto).expect("parses"));
    let mesh: u64 = file
        .parts
        .iter()
        .map(|p| p.mesh.vertex_bytes() + p.mesh.index_bytes())
        .sum();
    let ratio = peak as f64 / (bytes.len() as f64 + mesh as f64);
    eprintln!(
        "{} bytes of OBJ, {mesh} of mesh, peak {peak}: {ratio:.2}x",
        bytes.len()
    );
    ratio
}

#[test]
fn reading_an_obj_costs_at_most_three_times_its_file_and_mesh() {
    // One triangle written 200,000 times: 8 bytes of file a face, 108 bytes of mesh.
    let tiny_faces = format!("v 0 0 0\nv 1 0 0\nv 0 1 0\n{}", "f 1 2 3\n".repeat(200_000));
    let ratio = cost_ratio(&tiny_faces);
    assert!(
        ratio <= 3.0,
        "tiny faces: peak memory is {ratio:.2}x file + mesh"
    );

    // A 300x300 grid of quads with a normal and texture coordinates shared between faces.
    let ratio = cost_ratio(&shared_grid(300));
    assert!(
        ratio <= 3.0,
        "a shared grid: peak memory is {ratio:.2}x file + mesh"
    );

    // Read from a file, an OBJ is never held whole: beyond the mesh it yields, its reading
    // holds its attributes and a window of a few megabytes, far less than the file.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grid.obj");
    std::fs::write(&path, shared_grid(700)).unwrap();
    let (file, peak) = peak_during(|| {
        let mut source = source::open(&path, source::FileKind::Obj).unwrap();
        let size = source.len();
        obj::read_obj(&mut source, size, &path, Default::default(), None).expect("parses")
    });
    let mesh: u64 = file
        .parts
        .iter()
        .map(|p| p.mesh.vertex_bytes() + p.mesh.index_bytes())
        .sum();
    let file_bytes = std::fs::metadata(&path).unwrap().len();
    eprintln!("{file_bytes} bytes of OBJ read from its file, {mesh} of mesh, peak {peak}");
    assert!(
        peak as u64 <= mesh + file_bytes / 2,
        "reading a {file_bytes}-byte file to {mesh} bytes of mesh held {peak} at the peak"
    );
}

/// An `n` x `n` grid of quads whose faces share their corners' position, texture coordinate
/// and normal.
fn shared_grid(n: usize) -> String {
    let mut text = String::new();
    for y in 0..=n {
        for x in 0..=n {
            text.push_str(&format!(
                "v {x} {y} 0\nvt {} {}\n",
                x as f32 / n as f32,
                y as f32 / n as f32
            ));
        }
    }
    text.push_str("vn 0 0 1\n");
    let at = |x: usize, y: usize| y * (n + 1) + x + 1;
    for y in 0..n {
        for x in 0..n {
            let corners = [at(x, y), at(x + 1, y), at(x + 1, y + 1), at(x, y + 1)];
            let face: Vec<String> = corners.iter().map(|i| format!("{i}/{i}/1")).collect();
            text.push_str(&format!("f {}\n", face.join(" ")));
        }
    }
    text
}
