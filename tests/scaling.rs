//! Cost grows with the scene in proportion: loading the many-cubes grid and filling a World with
//! it asks the heap for the same per object at every size, and a still frame asks the same at
//! 4,000 entities as at 500. Counted by the allocator `phong bench` uses; the count is the
//! process's, so this file holds one test.

mod common;

use phong::bench::heap::{CountingAllocator, HeapUse, heap_during};
use phong::bench::write_many_cubes;
use phong::ecs::sync::sync_scene;
use phong::render::{Gpu, RenderSettings, SceneRenderer};

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

fn counted<T>(work: impl FnOnce() -> T) -> (T, HeapUse) {
    let (result, heap) = heap_during(work);
    (result, heap.expect("the counting allocator is installed"))
}

/// What loading `count` objects asks of the heap, what filling a World with them asks, and
/// what each of three still frames after the first asks.
fn costs(count: usize) -> (HeapUse, HeapUse, Vec<HeapUse>) {
    let folder = tempfile::tempdir().unwrap();
    let path = write_many_cubes(folder.path(), count, false).unwrap();
    let (scene, load) = counted(|| common::load(&path));
    let mut world = bevy_ecs::world::World::new();
    let (_, sync) = counted(|| sync_scene(&mut world, &scene));
    drop(scene);
    let gpu = Gpu::headless().expect("a device");
    let settings = RenderSettings::sized(64, 48, 1);
    let mut renderer = SceneRenderer::with_world(gpu, world, settings).expect("a renderer");
    renderer.render().expect("the first frame");
    let frames = (0..3)
        .map(|_| counted(|| renderer.render().expect("a frame")).1)
        .collect();
    (load, sync, frames)
}

#[test]
fn loading_grows_in_proportion_and_still_frames_cost_the_same_at_any_count() {
    let counts = [500, 1000, 2000, 4000];
    let measured: Vec<_> = counts.iter().map(|&n| costs(n)).collect();
    for (stage, pick) in [
        (
            "load",
            (|c: &(HeapUse, HeapUse, Vec<HeapUse>)| c.0) as fn(&_) -> HeapUse,
        ),
        ("sync", |c| c.1),
    ] {
        // What each doubling adds, per object added: the same at every size when the cost is
        // linear (a cost quadratic in the count would double it each time).
        let per_object = |field: fn(HeapUse) -> usize| -> Vec<f64> {
            counts
                .windows(2)
                .zip(measured.windows(2))
                .map(|(n, m)| {
                    let added = field(pick(&m[1])) as f64 - field(pick(&m[0])) as f64;
                    added / (n[1] - n[0]) as f64
                })
                .collect()
        };
        let allocations = per_object(|h| h.allocations);
        let bytes = per_object(|h| h.peak_bytes);
        let kept = per_object(|h| h.kept_bytes);
        eprintln!(
            "{stage} per object added: allocations {allocations:.1?}, peak bytes {bytes:.0?}, kept {kept:.0?}"
        );
        for (what, steps) in [
            ("allocations", &allocations),
            ("peak bytes", &bytes),
            ("bytes kept", &kept),
        ] {
            let (least, most) = steps
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), &s| (lo.min(s), hi.max(s)));
            assert!(
                most <= least * 1.25 + 2.0,
                "{stage}: {what} per object added grow with the count: {steps:.1?}"
            );
        }
        if stage == "sync" {
            // Entities go into the World as they are planned: filling it holds nothing beside
            // what it keeps (a plan of every entity held whole once doubled its peak).
            for (peak, kept) in bytes.iter().zip(&kept) {
                assert!(
                    *peak <= kept * 1.1,
                    "sync: {peak:.0} bytes an object at the peak, {kept:.0} kept"
                );
            }
        }
        // A cube's object: its transform, material and name, an entity and its slot; never a
        // copy of its file.
        assert!(
            bytes.iter().all(|&b| b < 2_000.0),
            "{stage}: {bytes:.0?} bytes an object"
        );
    }
    // Per frame: allocations made and the most bytes held at once, by count.
    let frames: Vec<Vec<(usize, usize)>> = measured
        .iter()
        .map(|c| c.2.iter().map(|h| (h.allocations, h.peak_bytes)).collect())
        .collect();
    eprintln!("still frames, (allocations, peak bytes): {frames:?}");
    let (fewest, least) = frames[0]
        .iter()
        .fold((0, 0), |(a, b), &(n, bytes)| (a.max(n), b.max(bytes)));
    for (count, frames) in counts.iter().zip(&frames) {
        for &(allocations, bytes) in frames {
            assert!(
                allocations <= fewest + 8 && bytes <= least + 4096,
                "a still frame of {count} entities makes {allocations} allocations and holds \
                 {bytes} bytes; of 500, {fewest} and {least}"
            );
        }
    }
}
