//! Hot reload with the real file watcher, in a temp folder: edits to the scene, its OBJ and its
//! texture reach the World; broken edits keep the last good scene and report the error.

mod common;

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use common::{QUAD_OBJ, folder_with};
use phong::assets::Limits;
use phong::core::material;
use phong::ecs::components::{Camera, FrameInput, MeshId, Meshes, Playback, Surface, Textures};
use phong::reload::{HotReload, ReloadOutcome, Reloader, apply_reload};

/// How long a reload may take before the test calls it hung: generous, because reload latency
/// is `phong bench reload`'s to measure, and these tests check only what a reload does.
const HUNG_AFTER: Duration = Duration::from_secs(10);

fn scene(preset: &str, eye_z: f32) -> String {
    format!(
        "Scene(camera: (eye: (0, 0, {eye_z}), target: (0, 0, 0)),
            lights: [Point(position: (0, 0, 2))],
            objects: [
                (name: \"quad\", obj: \"quad.obj\", material: Preset(\"{preset}\")),
                (name: \"crate\", obj: \"crate.obj\"),
            ])"
    )
}

const CRATE_MTL: &str = "newmtl wood\nKa 1 1 1\nKd 1 1 1\nmap_Kd wood.png\n";

fn crate_obj() -> String {
    format!("mtllib crate.mtl\nusemtl wood\n{QUAD_OBJ}")
}

fn write_png(path: &Path, rgb: [u8; 3]) {
    image::RgbaImage::from_pixel(4, 4, image::Rgba([rgb[0], rgb[1], rgb[2], 255]))
        .save(path)
        .unwrap();
}

/// Writes by temp file and rename, as many editors save.
fn save_like_an_editor(path: &Path, text: &str) {
    let temp = path.with_extension("tmp~");
    std::fs::write(&temp, text).unwrap();
    std::fs::rename(&temp, path).unwrap();
}

/// Waits for reloads until one satisfies `done`, failing after [`HUNG_AFTER`].
fn reload_until(
    reloader: &mut Reloader,
    world: &mut World,
    what: &str,
    done: impl Fn(&ReloadOutcome, &mut World) -> bool,
) {
    let started = Instant::now();
    while let Some(left) = HUNG_AFTER.checked_sub(started.elapsed()) {
        if let Some(outcome) = reloader.wait(world, left)
            && done(&outcome, world)
        {
            return;
        }
    }
    panic!("{what}: not seen within {HUNG_AFTER:?}");
}

fn quad_surface(world: &mut World) -> (Entity, Surface) {
    let mut query = world.query::<(Entity, &Name, &Surface)>();
    query
        .iter(world)
        .find(|(_, name, s)| name.as_str() == "quad" && s.maps.diffuse.is_none())
        .map(|(e, _, s)| (e, s.clone()))
        .expect("the quad part")
}

fn triangles_of(world: &mut World, part: &str) -> usize {
    let meshes = world.resource::<Meshes>().0.clone();
    let mut query = world.query::<(&Name, &MeshId, &Surface)>();
    query
        .iter(world)
        .find(|(name, _, s)| name.as_str() == part && s.maps.diffuse.is_some())
        .map(|(_, mesh, _)| meshes[mesh.0 as usize].triangle_count())
        .unwrap()
}

#[test]
fn edits_reach_the_world_and_broken_edits_keep_the_last_good_scene() {
    let dir = folder_with(&[
        ("scene.ron", &scene("ruby", 3.0)),
        ("quad.obj", QUAD_OBJ),
        ("crate.obj", &crate_obj()),
        ("crate.mtl", CRATE_MTL),
    ]);
    write_png(&dir.path().join("wood.png"), [200, 100, 50]);
    let scene_path = dir.path().join("scene.ron");
    let mut world = World::new();
    let mut reloader = Reloader::start(&scene_path, Limits::default(), &mut world, || {});
    assert!(reloader.error().is_none(), "{:?}", reloader.error());
    let (quad, surface) = quad_surface(&mut world);
    assert_eq!(&*surface.material, material::preset("ruby").unwrap());
    let meshes_before = world.resource::<Meshes>().0.clone();

    // The user moved the camera; a material edit must leave it where it is.
    let moved = {
        let mut cameras = world.query::<&mut Camera>();
        let mut camera = cameras.single_mut(&mut world).unwrap();
        camera.eye = glam::DVec3::new(5.0, 5.0, 5.0);
        *camera
    };

    // 1. A material edit: the same entity gets the new material.
    std::fs::write(&scene_path, scene("gold", 3.0)).unwrap();
    reload_until(&mut reloader, &mut world, "material change", |_, world| {
        *quad_surface(world).1.material == *material::preset("gold").unwrap()
    });
    assert_eq!(
        quad_surface(&mut world).0,
        quad,
        "updated in place, not respawned"
    );
    let meshes_after = &world.resource::<Meshes>().0;
    assert!(
        meshes_before
            .iter()
            .zip(meshes_after)
            .all(|(a, b)| Arc::ptr_eq(a, b)),
        "unchanged OBJ files are not parsed again, so no mesh is uploaded again"
    );
    let mut cameras = world.query::<&Camera>();
    assert_eq!(*cameras.single(&world).unwrap(), moved);

    // 2. Broken RON: the error names the place, the old scene stays.
    save_like_an_editor(
        &scene_path,
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),\n  objects: [(obj: \"quad.obj\",]\n)",
    );
    reload_until(
        &mut reloader,
        &mut world,
        "broken RON reported",
        |outcome, _| matches!(outcome, ReloadOutcome::Failed(p) if p.to_string().contains("scene.ron:2:")),
    );
    assert!(reloader.error().is_some());
    let (entity, surface) = quad_surface(&mut world);
    assert_eq!(entity, quad, "the last good scene's entity is still there");
    assert_eq!(*surface.material, *material::preset("gold").unwrap());

    // 3. Fixed again: it reloads, and editing the scene's camera moves the camera.
    save_like_an_editor(&scene_path, &scene("jade", 4.0));
    reload_until(
        &mut reloader,
        &mut world,
        "fixed scene",
        |outcome, world| {
            matches!(outcome, ReloadOutcome::Applied { report, .. } if report.camera_changed)
                && *quad_surface(world).1.material == *material::preset("jade").unwrap()
        },
    );
    assert!(reloader.error().is_none());
    let mut cameras = world.query::<&Camera>();
    assert_eq!(
        cameras.single(&world).unwrap().eye,
        glam::DVec3::new(0.0, 0.0, 4.0)
    );

    // 4. The OBJ changes: its mesh is rebuilt.
    assert_eq!(triangles_of(&mut world, "quad"), 2);
    std::fs::write(
        dir.path().join("crate.obj"),
        format!("{}f 1/1 2/2 3/3\n", crate_obj()),
    )
    .unwrap();
    reload_until(&mut reloader, &mut world, "mesh rebuilt", |_, world| {
        triangles_of(world, "quad") == 3
    });

    // 5. The texture changes: the image is replaced.
    let texture_before = world.resource::<Textures>().0[0].clone();
    assert_eq!(&texture_before.rgba[..3], &[200, 100, 50]);
    write_png(&dir.path().join("wood.png"), [10, 20, 30]);
    reload_until(&mut reloader, &mut world, "texture replaced", |_, world| {
        world.resource::<Textures>().0[0].rgba[..3] == [10, 20, 30]
    });

    // 6. A missing texture is a soft problem: the scene reloads, the part drawn without it and
    //    the warning kept with the scene, until the file is back.
    std::fs::remove_file(dir.path().join("wood.png")).unwrap();
    reload_until(
        &mut reloader,
        &mut world,
        "missing texture warned about",
        |outcome, _| matches!(outcome, ReloadOutcome::Applied { .. }),
    );
    assert!(reloader.error().is_none());
    let warnings = &reloader.scene().unwrap().warnings;
    assert!(
        warnings
            .iter()
            .any(|w| w.to_string().contains("wood.png: cannot read texture")),
        "{warnings:?}"
    );
    let mut maps = world.query::<(&Name, &Surface)>();
    assert!(
        maps.iter(&world)
            .filter(|(name, _)| name.as_str() == "quad")
            .all(|(_, s)| s.maps.diffuse.is_none()),
        "the crate's quad is drawn without its texture"
    );
    write_png(&dir.path().join("wood.png"), [1, 2, 3]);
    reload_until(&mut reloader, &mut world, "texture back", |_, world| {
        world
            .resource::<Textures>()
            .0
            .first()
            .is_some_and(|t| t.rgba[..3] == [1, 2, 3])
    });
    assert!(reloader.scene().unwrap().warnings.is_empty());
}

#[test]
fn a_scene_broken_at_launch_loads_once_it_is_fixed() {
    let dir = folder_with(&[(
        "scene.ron",
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"quad.obj\")])",
    )]);
    let scene_path = dir.path().join("scene.ron");
    let mut world = World::new();
    let mut reloader = Reloader::start(&scene_path, Limits::default(), &mut world, || {});
    let error = reloader.error().expect("the OBJ is missing").to_string();
    assert!(
        error.contains("quad.obj: error: cannot read OBJ file"),
        "{error}"
    );
    assert!(world.query::<&Surface>().iter(&world).next().is_none());

    // Creating the missing OBJ is enough: its folder is watched although it never loaded.
    std::fs::write(dir.path().join("quad.obj"), QUAD_OBJ).unwrap();
    reload_until(
        &mut reloader,
        &mut world,
        "load once fixed",
        |outcome, _| matches!(outcome, ReloadOutcome::Applied { .. }),
    );
    assert_eq!(world.query::<&Surface>().iter(&world).count(), 1);

    // Removing an object despawns its entities.
    std::fs::write(
        &scene_path,
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)))",
    )
    .unwrap();
    reload_until(
        &mut reloader,
        &mut world,
        "object removed",
        |outcome, _| matches!(outcome, ReloadOutcome::Applied { report, .. } if report.despawned == 1),
    );
    assert_eq!(world.query::<&Surface>().iter(&world).count(), 0);
}

#[test]
fn files_in_folders_made_after_launch_are_seen() {
    let dir = folder_with(&[(
        "scene.ron",
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"models/deep/quad.obj\")])",
    )]);
    let mut world = World::new();
    let mut reloader = Reloader::start(
        &dir.path().join("scene.ron"),
        Limits::default(),
        &mut world,
        || {},
    );
    assert!(
        reloader.error().is_some(),
        "the OBJ's folder does not exist yet"
    );
    // The nearest folder that exists is watched, then each new one on the way.
    std::fs::create_dir(dir.path().join("models")).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    std::fs::create_dir(dir.path().join("models/deep")).unwrap();
    std::thread::sleep(Duration::from_millis(200));
    std::fs::write(dir.path().join("models/deep/quad.obj"), QUAD_OBJ).unwrap();
    reload_until(
        &mut reloader,
        &mut world,
        "the OBJ in its new folder",
        |outcome, _| matches!(outcome, ReloadOutcome::Applied { .. }),
    );
    assert_eq!(world.query::<&Surface>().iter(&world).count(), 1);
}

/// Parts that share a name (a group split by material) keep one entity each across reloads.
#[test]
fn reloading_keeps_one_entity_per_part_when_part_names_repeat() {
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\ng a\nusemtl red\nf 1 2 3\nusemtl blue\nf 1 3 4\n";
    let dir = folder_with(&[
        ("split.obj", obj),
        ("m.mtl", "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n"),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"split.obj\")])",
        ),
    ]);
    let scene = common::load(&dir.path().join("scene.ron"));
    let mut world = World::new();
    phong::ecs::sync::sync_scene(&mut world, &scene);
    let parts = |world: &mut World| world.query::<&Surface>().iter(world).count();
    assert_eq!(parts(&mut world), 2);
    let report = phong::ecs::sync::sync_scene(&mut world, &scene);
    assert_eq!(
        (report.spawned, report.despawned, report.updated),
        (0, 0, 0)
    );
    assert_eq!(parts(&mut world), 2, "no ghost entity");
}

/// A reload while the clock stands still leaves animated entities where the clock says.
#[test]
fn reloading_at_a_standing_clock_keeps_animated_poses() {
    let scene = common::load(&common::repo().join("scenes/animated_cornell_box.ron"));
    let mut world = World::new();
    phong::ecs::sync::sync_scene(&mut world, &scene);
    world
        .resource_mut::<phong::ecs::components::SceneClock>()
        .seconds = 1.5;
    let mut schedule = phong::ecs::frame_schedule();
    schedule.run(&mut world);
    let light = |world: &mut World| {
        world
            .query::<(&Name, &phong::core::transform::Transform)>()
            .iter(world)
            .find(|(n, _)| n.as_str() == "light 0")
            .map(|(_, t)| *t)
            .unwrap()
    };
    let posed = light(&mut world);
    let report = phong::ecs::sync::sync_scene(&mut world, &scene);
    schedule.run(&mut world);
    assert_eq!(light(&mut world), posed);
    assert_eq!(report.updated, 0, "an unchanged scene updates nothing");
}

#[test]
fn the_first_scene_starts_its_time_when_it_arrives_not_when_the_viewer_started() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\", animations: [Spin(axis: (0, 1, 0), period: 4)])])",
        ),
    ]);
    let mut world = World::new();
    world.insert_resource(Playback::starting_at(2.0));
    // The load lands ten seconds into the viewer's run.
    world.insert_resource(FrameInput {
        elapsed: Duration::from_secs(10),
        ..FrameInput::default()
    });
    let reloader = Reloader::start_loading(&dir.path().join("scene.ron"), Limits::default(), || {});
    world.insert_non_send(HotReload::new(reloader));
    let started = Instant::now();
    while world.query::<&Surface>().iter(&world).next().is_none() {
        assert!(started.elapsed() < HUNG_AFTER, "the scene never loaded");
        std::thread::sleep(Duration::from_millis(10));
        apply_reload(&mut world);
    }
    let playback = world.resource::<Playback>();
    assert_eq!(playback.scene_seconds(Duration::from_secs(10)), 2.0);
    assert_eq!(playback.scene_seconds(Duration::from_secs(11)), 3.0);
}

#[test]
fn an_mtl_edit_that_makes_a_part_transparent_or_cut_out_updates_it_in_place() {
    let obj = format!("mtllib glass.mtl\nusemtl glass\n{QUAD_OBJ}");
    let dir = folder_with(&[
        ("glass.obj", &obj),
        ("glass.mtl", "newmtl glass\nKd 0.2 0.4 0.9\n"),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"glass.obj\")])",
        ),
    ]);
    write_png(&dir.path().join("mask.png"), [255, 255, 255]);
    let mut world = World::new();
    let mut reloader = Reloader::start(
        &dir.path().join("scene.ron"),
        Limits::default(),
        &mut world,
        || {},
    );
    let glass = |world: &mut World| {
        let mut query = world.query::<(Entity, &Surface)>();
        let (entity, surface) = query.single(world).unwrap();
        (entity, surface.clone())
    };
    let (entity, surface) = glass(&mut world);
    assert!(!surface.material.is_blended() && surface.maps.alpha.is_none());
    let mtl = dir.path().join("glass.mtl");
    save_like_an_editor(&mtl, "newmtl glass\nKd 0.2 0.4 0.9\nTr 0.6\n");
    reload_until(&mut reloader, &mut world, "Tr 0.6", |_, world| {
        (glass(world).1.material.opacity - 0.4).abs() < 1e-6
    });
    assert_eq!(
        glass(&mut world).0,
        entity,
        "updated in place, not respawned"
    );
    save_like_an_editor(&mtl, "newmtl glass\nKd 0.2 0.4 0.9\nmap_d mask.png\n");
    reload_until(&mut reloader, &mut world, "map_d", |_, world| {
        let (_, surface) = glass(world);
        !surface.material.is_blended() && surface.maps.alpha.is_some()
    });
    assert_eq!(glass(&mut world).0, entity);
}
