//! The inner loops phong's speed rests on, each on its own under criterion: reading an OBJ, the
//! scene file of many objects, and one animated entity's pose and draw matrices. `phong bench`
//! measures the whole paths these sit in, against their baselines.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use phong::core::animation::{self, Animation, Spin};
use phong::core::transform::{DrawMatrices, Transform};
use phong::scene::Groups;

fn obj_reading(c: &mut Criterion) {
    let text = phong::bench::generated_obj(100_000);
    let mut group = c.benchmark_group("obj");
    group.throughput(Throughput::Bytes(text.len() as u64));
    group.bench_function("parse 100k triangles with vt and vn", |b| {
        b.iter(|| {
            phong::assets::obj::parse_obj(
                black_box(text.as_bytes()),
                Path::new("g.obj"),
                Groups::Auto,
            )
            .expect("the generated OBJ parses")
        })
    });
    group.finish();
}

fn scene_parsing(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("a temp folder");
    let path =
        phong::bench::write_many_cubes(dir.path(), 10_000, true).expect("the scene is written");
    let text = std::fs::read_to_string(&path).expect("the scene reads back");
    let mut group = c.benchmark_group("scene");
    group.throughput(Throughput::Elements(10_000));
    group.bench_function("parse 10k animated objects", |b| {
        b.iter(|| phong::scene::parse_scene_desc(black_box(&text), &path).expect("it parses"))
    });
    group.finish();
}

fn entity_pose(c: &mut Criterion) {
    let spin = Animation::Spin(Spin {
        axis: [0.0, 1.0, 0.0],
        period: 4.0,
        phase_degrees: 0.0,
        pivot: [0.0; 3],
    });
    let animations = [spin];
    let base = Transform::from_translation(glam::DVec3::new(10.0, 0.0, -4.0));
    c.bench_function("entity: spin pose and draw matrices", |b| {
        let mut time = 0.0;
        b.iter(|| {
            time += 1.0 / 60.0;
            DrawMatrices::of(&animation::apply(&animations, &base, black_box(time)))
        })
    });
}

criterion_group!(benches, obj_reading, scene_parsing, entity_pose);
criterion_main!(benches);
