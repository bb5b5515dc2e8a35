//! Hot reload under a long, mixed run of edits driven through the real watcher: valid and
//! broken versions of the scene, the OBJ and the MTL, files written in one go, saved by rename,
//! written slowly in two halves, deleted and made again. Every version gets its outcome, every
//! broken one is reported, and at the end the World equals what the last files give.

mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use bevy_ecs::prelude::*;
use phong::assets::Limits;
use phong::ecs::components::{MeshId, Meshes, SceneKey, Surface};
use phong::reload::{DEBOUNCE, ReloadOutcome, Reloader};

const EDITS: usize = 320;
const PRESETS: [&str; 4] = ["ruby", "gold", "jade", "pearl"];
/// Longer than any reload of these small files takes, debounce included.
const OUTCOME_WITHIN: Duration = Duration::from_secs(5);
/// How long a load of the large OBJ may take to begin: a check that the edit was seen at all,
/// not of how soon (`phong bench reload` measures that). The loader runs at nice 10, so on
/// cores that other work keeps busy it gets a tenth of their time, and a debug build's start
/// once took more than 5 s there.
const LOAD_BEGINS_WITHIN: Duration = Duration::from_secs(30);

fn scene(preset: &str, obj: &str) -> String {
    format!(
        "Scene(camera: (eye: (0, 0, 4), target: (0, 0, 0)), lights: [Point(position: (0, 1, 3))],
            objects: [(name: \"a\", obj: {obj:?}, material: Preset({preset:?})), (name: \"b\", obj: \"b.obj\")])"
    )
}

/// A fan of `faces` triangles, using the MTL's material `m`.
fn obj(faces: usize) -> String {
    let mut text = String::from("mtllib b.mtl\nv 0 0 0\n");
    for i in 0..=faces {
        let angle = i as f32 * 0.3;
        text.push_str(&format!("v {} {} 0\n", angle.cos(), angle.sin()));
    }
    text.push_str("usemtl m\n");
    for i in 0..faces {
        text.push_str(&format!("f 1 {} {}\n", i + 2, i + 3));
    }
    text
}

fn mtl(red: f32) -> String {
    format!("newmtl m\nKd {red} 0.5 0.5\n")
}

/// Editors save in different ways; each is one way of putting `text` at `path`.
#[derive(Clone, Copy, Debug)]
enum Save {
    Write,
    RenameOver,
    /// Half, a pause longer than the watcher's debounce, then the rest, in one open file.
    Slowly,
}

/// Puts `text` at `path`, marked with a counter so no two saves hold the same bytes (a save of
/// unchanged bytes needs, and gets, no load).
fn save(path: &Path, text: &str, how: Save) {
    static SAVES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = SAVES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let comment = if path.extension().is_some_and(|e| e == "ron") {
        "//"
    } else {
        "#"
    };
    let text = format!("{comment} save {n}\n{text}");
    let text = text.as_str();
    match how {
        Save::Write => std::fs::write(path, text).unwrap(),
        Save::RenameOver => {
            let temp = path.with_extension("swp");
            std::fs::write(&temp, text).unwrap();
            std::fs::rename(&temp, path).unwrap();
        }
        Save::Slowly => {
            let mut file = std::fs::File::create(path).unwrap();
            let (first, rest) = text.split_at(text.len() / 2);
            file.write_all(first.as_bytes()).unwrap();
            file.flush().unwrap();
            std::thread::sleep(DEBOUNCE * 3);
            file.write_all(rest.as_bytes()).unwrap();
        }
    }
}

/// What an edit broke, so the next edit can mend it.
#[derive(Clone, Copy, Debug)]
enum Broken {
    Scene,
    Obj,
    Mtl,
    Removed,
    Preset,
}

/// The World as the renderer sees it: every scene entity's key, material and triangle count.
fn summary(world: &mut World) -> Vec<(String, String, usize)> {
    let meshes = world.resource::<Meshes>().0.clone();
    let mut rows: Vec<_> = world
        .query::<(&SceneKey, &Surface, &MeshId)>()
        .iter(world)
        .map(|(key, surface, mesh)| {
            let m = &surface.material;
            (
                key.0.clone(),
                format!("{} {:?} {:?}", m.name, m.diffuse, m.ambient),
                meshes[mesh.0 as usize].triangle_count(),
            )
        })
        .collect();
    rows.sort();
    rows
}

/// A deterministic stream of small numbers, so a failing run can be replayed.
struct Dice(u64);

impl Dice {
    fn roll(&mut self, sides: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) % sides
    }
}

/// The first version of the files in `dir`, loaded by a reloader watching them.
fn start_in(dir: &Path) -> (World, Reloader) {
    std::fs::write(dir.join("a.obj"), obj(3)).unwrap();
    std::fs::write(dir.join("b.obj"), obj(2)).unwrap();
    std::fs::write(dir.join("b.mtl"), mtl(1.0)).unwrap();
    std::fs::write(dir.join("scene.ron"), scene("ruby", "a.obj")).unwrap();
    let mut world = World::new();
    let reloader = Reloader::start(&dir.join("scene.ron"), Limits::default(), &mut world, || {});
    assert!(reloader.error().is_none(), "{:?}", reloader.error());
    (world, reloader)
}

#[test]
fn a_long_mixed_run_of_edits_ends_with_the_world_the_last_files_give() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| -> PathBuf { dir.path().join(name) };
    let (mut world, mut reloader) = start_in(dir.path());

    let mut dice = Dice(7);
    let mut broken: Option<Broken> = None;
    let (mut failures_seen, mut broken_versions) = (0, 0);
    let ways = [Save::Write, Save::RenameOver, Save::Slowly];
    for edit in 0..EDITS {
        let how = ways[dice.roll(if edit % 10 == 0 { 3 } else { 2 }) as usize];
        let preset = PRESETS[dice.roll(4) as usize];
        let faces = 1 + dice.roll(6) as usize;
        let red = dice.roll(10) as f32 / 10.0;
        // Each edit writes one file: it breaks one thing, mends what is broken, or changes a
        // good file for another good one.
        broken = match broken.take() {
            Some(Broken::Scene | Broken::Preset) => {
                save(&path("scene.ron"), &scene(preset, "a.obj"), how);
                None
            }
            Some(Broken::Obj) => {
                save(&path("a.obj"), &obj(faces), how);
                None
            }
            // Made again from nothing: a new file is complete only once written in one go.
            Some(Broken::Removed) => {
                save(&path("a.obj"), &obj(faces), Save::Write);
                None
            }
            Some(Broken::Mtl) => {
                save(&path("b.mtl"), &mtl(red), how);
                None
            }
            None if dice.roll(4) == 0 => {
                let breaking = [
                    Broken::Scene,
                    Broken::Obj,
                    Broken::Mtl,
                    Broken::Removed,
                    Broken::Preset,
                ][dice.roll(5) as usize];
                match breaking {
                    Broken::Scene => save(&path("scene.ron"), "Scene(camera: (eye: (0, 0", how),
                    Broken::Obj => save(&path("a.obj"), "v 0 0 0\nf 1 2 3\n", how),
                    Broken::Mtl => save(&path("b.mtl"), "newmtl m\nKd 0.1 0.2\n", how),
                    Broken::Removed => std::fs::remove_file(path("a.obj")).unwrap(),
                    Broken::Preset => save(&path("scene.ron"), &scene("unobtainium", "a.obj"), how),
                }
                Some(breaking)
            }
            None => {
                match dice.roll(3) {
                    0 => save(&path("scene.ron"), &scene(preset, "a.obj"), how),
                    1 => save(&path("a.obj"), &obj(faces), how),
                    _ => save(&path("b.mtl"), &mtl(red), how),
                }
                None
            }
        };
        broken_versions += usize::from(broken.is_some());
        let outcome = reloader
            .wait(&mut world, OUTCOME_WITHIN)
            .unwrap_or_else(|| {
                panic!("edit {edit} ({how:?}): no reload within {OUTCOME_WITHIN:?}")
            });
        match (&outcome, &broken) {
            (ReloadOutcome::Failed(problems), Some(_)) => {
                failures_seen += 1;
                assert!(!problems.errors.is_empty());
            }
            (ReloadOutcome::Applied { .. }, None) => {}
            (outcome, expected) => {
                panic!("edit {edit} ({how:?}, expected {expected:?}): {outcome}")
            }
        }
    }
    // One edit, one load: a load of a half-written file, or of a version twice, would have
    // shown above as an outcome out of step with its edit, or shows here as one left over.
    std::thread::sleep(DEBOUNCE * 4);
    assert!(
        reloader.poll(&mut world).is_empty(),
        "loads left over after the last edit"
    );
    assert_eq!(
        failures_seen, broken_versions,
        "every broken version is reported"
    );
    assert!(
        broken_versions > EDITS / 10,
        "the run broke files often enough to matter"
    );

    if broken.is_some() {
        std::fs::write(path("a.obj"), obj(4)).unwrap();
        std::fs::write(path("b.mtl"), mtl(0.3)).unwrap();
        std::fs::write(path("scene.ron"), scene("gold", "a.obj")).unwrap();
        std::thread::sleep(DEBOUNCE * 6);
        while reloader.wait(&mut world, DEBOUNCE * 4).is_some() {}
    }
    let fresh = phong::assets::load_scene(&path("scene.ron")).unwrap();
    let mut expected = phong::ecs::scene_world(&fresh);
    assert_eq!(summary(&mut world), summary(&mut expected));
}

#[test]
fn an_edit_that_lands_while_a_load_runs_is_loaded_after_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| -> PathBuf { dir.path().join(name) };
    let (mut world, mut reloader) = start_in(dir.path());

    for round in 0..6u32 {
        // A version of the OBJ large enough to take a while to read...
        // (renamed into place, so no load meets it half written).
        save(&path("a.obj"), &obj(1_500_000), Save::RenameOver);
        let asked = std::time::Instant::now();
        let parsing = |reloader: &Reloader| reloader.progress().is_some_and(|p| p.share < 1.0);
        while !parsing(&reloader) {
            assert!(
                asked.elapsed() < LOAD_BEGINS_WITHIN,
                "round {round}: no load began"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        // ... and, at a moment further into its load each round, an edit of the same file, the
        // scene or the MTL.
        std::thread::sleep(Duration::from_millis(u64::from(round) * 15));
        assert!(parsing(&reloader), "round {round}: the load ended too soon");
        match round % 3 {
            0 => save(&path("a.obj"), &obj(5), Save::Write),
            1 => save(
                &path("scene.ron"),
                &scene(PRESETS[round as usize % 4], "a.obj"),
                Save::Write,
            ),
            _ => save(&path("b.mtl"), &mtl(round as f32 / 10.0), Save::Write),
        }
        // Every load applies, and the World comes to what the files now hold: within a deadline
        // long enough for loads slowed by the other test beside this one.
        let fresh = phong::assets::load_scene(&path("scene.ron")).unwrap();
        let expected = summary(&mut phong::ecs::scene_world(&fresh));
        let deadline = std::time::Instant::now() + Duration::from_secs(60);
        loop {
            match reloader.wait(&mut world, Duration::from_millis(500)) {
                Some(outcome) => assert!(
                    matches!(outcome, ReloadOutcome::Applied { .. }),
                    "round {round}: {outcome}"
                ),
                None if summary(&mut world) == expected => break,
                None => {}
            }
            assert!(
                std::time::Instant::now() < deadline,
                "round {round}: the World is not what the files give: {:?} for {expected:?}",
                summary(&mut world)
            );
        }
    }
}
