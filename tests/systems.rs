//! The frame schedule's interactive systems fed synthetic input, without a window.

mod common;

use std::sync::Arc;
use std::time::Duration;

use bevy_ecs::prelude::*;
use glam::Vec2;
use phong::core::camera::CameraInput;
use phong::ecs::components::{
    Camera, CameraRig, FrameInput, PartOf, Playback, SceneClock, Surface,
};
use phong::ecs::{Interact, add_interactive_systems, frame_schedule, sync::sync_scene};

fn world_of(scene: &str) -> (World, Schedule) {
    let mut world = World::new();
    sync_scene(&mut world, &common::load(&common::repo().join(scene)));
    let camera = *world.query::<&Camera>().single(&world).unwrap();
    world.insert_resource(CameraRig::from_camera(&camera));
    world.insert_resource(Playback::default());
    world.insert_resource(FrameInput::default());
    let mut schedule = frame_schedule();
    add_interactive_systems(&mut schedule);
    (world, schedule)
}

fn run_frame(world: &mut World, schedule: &mut Schedule, camera: CameraInput, dt: f64) {
    *world.resource_mut::<FrameInput>() = FrameInput {
        camera,
        dt,
        viewport: (800, 600),
        ..FrameInput::default()
    };
    schedule.run(world);
}

/// A frame with no input at `elapsed` since the viewer's first frame.
fn run_frame_at(world: &mut World, schedule: &mut Schedule, elapsed: Duration) {
    *world.resource_mut::<FrameInput>() = FrameInput {
        elapsed,
        viewport: (800, 600),
        ..FrameInput::default()
    };
    schedule.run(world);
}

fn clock(world: &World) -> f64 {
    world.resource::<SceneClock>().seconds
}

/// How many frames the animation saw the clock change in.
#[derive(Resource, Default)]
struct ClockChanges(u32);

fn count_clock_changes(clock: Res<SceneClock>, mut changes: ResMut<ClockChanges>) {
    if clock.is_changed() {
        changes.0 += 1;
    }
}

/// The animated box, with [`ClockChanges`] counting after the clock system.
fn animated_world_counting_clock_changes() -> (World, Schedule) {
    let (mut world, mut schedule) = world_of("scenes/animated_cornell_box.ron");
    world.init_resource::<ClockChanges>();
    schedule.add_systems(count_clock_changes.after(Interact));
    (world, schedule)
}

fn clock_changes(world: &World) -> u32 {
    world.resource::<ClockChanges>().0
}

#[test]
fn a_drag_orbits_the_camera_about_its_target() {
    let (mut world, mut schedule) = world_of("scenes/cornell_box.ron");
    let before = *world.query::<&Camera>().single(&world).unwrap();
    let drag = CameraInput {
        orbit_drag: Vec2::new(200.0, 0.0),
        ..Default::default()
    };
    run_frame(&mut world, &mut schedule, drag, 0.0);
    let unchanged = *world.query::<&Camera>().single(&world).unwrap();
    assert_eq!(
        unchanged.eye, before.eye,
        "dt = 0: the glide has not started"
    );
    run_frame(&mut world, &mut schedule, CameraInput::default(), 10.0);
    let after = *world.query::<&Camera>().single(&world).unwrap();
    assert_eq!(after.target, before.target);
    let distance = |c: &Camera| (c.eye - c.target).length();
    assert!((distance(&after) - distance(&before)).abs() < 1e-4);
    assert!(
        (after.eye - before.eye).length() > 0.5,
        "{} -> {}",
        before.eye,
        after.eye
    );
    assert_eq!(
        after.eye.y, before.eye.y,
        "a horizontal drag keeps the height"
    );
}

#[test]
fn the_clock_follows_elapsed_time_unless_paused_and_only_in_animated_scenes() {
    let (mut world, mut schedule) = world_of("scenes/animated_cornell_box.ron");
    run_frame_at(&mut world, &mut schedule, Duration::ZERO);
    assert_eq!(clock(&world), 0.0, "the first frame shows time zero");
    run_frame_at(&mut world, &mut schedule, Duration::from_millis(500));
    assert_eq!(clock(&world), 0.5);
    let now = Duration::from_millis(500);
    world.resource_mut::<Playback>().scale_speed(now, 2.0);
    run_frame_at(&mut world, &mut schedule, Duration::from_secs(1));
    assert_eq!(clock(&world), 1.5);
    world
        .resource_mut::<Playback>()
        .pause(Duration::from_secs(1));
    run_frame_at(&mut world, &mut schedule, Duration::from_millis(1500));
    assert_eq!(clock(&world), 1.5);
    let light = |world: &mut World| {
        world
            .query::<(&Name, &phong::core::transform::Transform)>()
            .iter(world)
            .find(|(n, _)| n.as_str() == "light 0")
            .unwrap()
            .1
            .translation
    };
    let paused_at = light(&mut world);
    world
        .resource_mut::<Playback>()
        .resume(Duration::from_millis(1500));
    run_frame_at(&mut world, &mut schedule, Duration::from_secs(2));
    assert_eq!(clock(&world), 2.5);
    assert_ne!(light(&mut world), paused_at, "the light orbits again");

    let (mut still, mut schedule) = world_of("scenes/cornell_box.ron");
    run_frame_at(&mut still, &mut schedule, Duration::from_millis(500));
    assert_eq!(clock(&still), 0.0, "a still scene has no clock work");
}

#[test]
fn a_year_of_elapsed_time_is_exactly_a_year_of_scene_time() {
    let (mut world, mut schedule) = world_of("scenes/animated_cornell_box.ron");
    run_frame_at(&mut world, &mut schedule, Duration::ZERO);
    let year = Duration::from_secs(365 * 86400);
    run_frame_at(&mut world, &mut schedule, year);
    assert_eq!(clock(&world), 31_536_000.0);
    // A frame's worth later is still exact to the nanosecond the Duration holds.
    run_frame_at(
        &mut world,
        &mut schedule,
        year + Duration::from_nanos(16_666_667),
    );
    assert_eq!(clock(&world), 31_536_000.016_666_667);
}

#[test]
fn a_pause_takes_no_scene_time_and_marks_nothing_changed() {
    let (mut world, mut schedule) = animated_world_counting_clock_changes();
    let at = |seconds: u64| Duration::from_secs(seconds);
    run_frame_at(&mut world, &mut schedule, at(100));
    assert_eq!(clock(&world), 100.0);
    // As the viewer does: the key is handled at the frame's time, then the frame runs.
    world.resource_mut::<Playback>().pause(at(101));
    run_frame_at(&mut world, &mut schedule, at(101));
    assert_eq!(clock(&world), 101.0);
    let changes = clock_changes(&world);
    for waited in 1..=10 {
        run_frame_at(&mut world, &mut schedule, at(101 + waited));
        assert_eq!(clock(&world), 101.0, "{waited} s into the pause");
    }
    assert_eq!(
        clock_changes(&world),
        changes,
        "a paused clock is never marked changed"
    );
    world.resource_mut::<Playback>().resume(at(111));
    run_frame_at(&mut world, &mut schedule, at(111));
    assert_eq!(clock(&world), 101.0, "resuming does not jump");
    run_frame_at(&mut world, &mut schedule, at(112));
    assert_eq!(clock(&world), 102.0, "the 10 s paused are not shown");
    assert_eq!(clock_changes(&world), changes + 1);
}

#[test]
fn a_speed_change_keeps_scene_time_continuous() {
    let (mut world, mut schedule) = world_of("scenes/animated_cornell_box.ron");
    // Not a whole number of anything, so an anchor taken at the wrong moment would show.
    let switch = Duration::from_nanos(7_123_456_789);
    run_frame_at(&mut world, &mut schedule, switch);
    let before = clock(&world);
    world.resource_mut::<Playback>().scale_speed(switch, 2.0);
    run_frame_at(&mut world, &mut schedule, switch);
    assert_eq!(clock(&world), before, "at the switch to ×2");
    let second_switch = switch + Duration::from_secs(1);
    run_frame_at(&mut world, &mut schedule, second_switch);
    assert_eq!(clock(&world), before + 2.0, "1 s at ×2");
    world
        .resource_mut::<Playback>()
        .scale_speed(second_switch, 0.125);
    run_frame_at(&mut world, &mut schedule, second_switch);
    assert_eq!(clock(&world), before + 2.0, "at the switch to ×0.25");
    run_frame_at(
        &mut world,
        &mut schedule,
        second_switch + Duration::from_secs(4),
    );
    assert_eq!(clock(&world), before + 2.0 + 1.0, "4 s at ×0.25");
    assert_eq!(world.resource::<Playback>().speed(), 0.25);

    let mut playback = Playback::default();
    for _ in 0..2000 {
        playback.scale_speed(switch, 2.0);
    }
    assert!(
        playback.speed().is_finite(),
        "doubling stops short of infinity"
    );
    for _ in 0..4000 {
        playback.scale_speed(switch, 0.5);
    }
    assert!(playback.speed() > 0.0, "halving stops short of zero");
}

#[test]
fn a_scripted_frame_shows_its_own_time_whatever_the_elapsed_time() {
    let (mut world, mut schedule) = world_of("scenes/animated_cornell_box.ron");
    world.resource_mut::<Playback>().pause(Duration::ZERO);
    *world.resource_mut::<FrameInput>() = FrameInput {
        elapsed: Duration::from_secs(3),
        scripted_time: Some(29.0 / 60.0),
        ..FrameInput::default()
    };
    schedule.run(&mut world);
    assert_eq!(clock(&world), 29.0 / 60.0);
}

#[test]
fn an_animated_camera_follows_its_animation_and_leaves_the_rig_in_its_mode() {
    let (mut world, mut schedule) = world_of("scenes/bunny_turntable.ron");
    run_frame(
        &mut world,
        &mut schedule,
        CameraInput {
            toggle_fly: true,
            ..CameraInput::default()
        },
        0.0,
    );
    let start = *world.query::<&Camera>().single(&world).unwrap();
    run_frame_at(&mut world, &mut schedule, Duration::from_millis(1500));
    let quarter = *world.query::<&Camera>().single(&world).unwrap();
    // The scene spins the eye a quarter of the way round the target in 1.5 s of its 6 s.
    let (from, to) = (start.eye - start.target, quarter.eye - quarter.target);
    let turned = from.with_y(0.0).angle_between(to.with_y(0.0));
    assert!(
        (turned - std::f64::consts::FRAC_PI_2).abs() < 1e-9,
        "the eye turned {turned} rad"
    );
    assert!((from.y - to.y).abs() < 1e-12, "the eye keeps its height");
    let rig = &world.resource::<CameraRig>().0;
    assert_eq!(rig.mode(), phong::core::camera::CameraMode::Fly);
    assert!(
        (rig.eye() - quarter.eye).length() < 1e-9,
        "the rig stands where the animation put the camera, for when time stops"
    );
}

#[test]
fn parts_with_equal_materials_share_one_and_an_edited_part_gets_its_own() {
    let scene = |third: &str| {
        format!(
            "Scene(camera: (eye: (0, 0, 9), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))],
                objects: [
                    (name: \"a\", obj: \"quad.obj\", material: Preset(\"gold\")),
                    (name: \"b\", obj: \"quad.obj\", material: Preset(\"gold\"), transform: (translate: (3, 0, 0))),
                    (name: \"c\", obj: \"quad.obj\", material: Preset(\"{third}\"), transform: (translate: (6, 0, 0))),
                ])"
        )
    };
    let dir = common::folder_with(&[
        ("scene.ron", &scene("gold")),
        ("quad.obj", common::QUAD_OBJ),
    ]);
    let path = dir.path().join("scene.ron");
    let surfaces = |world: &mut World| {
        let mut query = world.query::<(&PartOf, &Surface)>();
        let mut surfaces: Vec<_> = query
            .iter(world)
            .map(|(part_of, surface)| (part_of.0.clone(), surface.material.clone()))
            .collect();
        surfaces.sort_by(|x, y| x.0.cmp(&y.0));
        surfaces.into_iter().map(|(_, m)| m).collect::<Vec<_>>()
    };
    let mut world = World::new();
    sync_scene(&mut world, &common::load(&path));
    let [a, b, c] = &surfaces(&mut world)[..] else {
        panic!("three parts");
    };
    assert!(Arc::ptr_eq(a, b) && Arc::ptr_eq(b, c), "one gold for all");

    std::fs::write(&path, scene("ruby")).unwrap();
    sync_scene(&mut world, &common::load(&path));
    let [a, b, c] = &surfaces(&mut world)[..] else {
        panic!("three parts");
    };
    assert!(Arc::ptr_eq(a, b), "the two gold parts still share");
    assert!(!Arc::ptr_eq(b, c));
    assert_eq!(a.name, "gold");
    assert_eq!(c.name, "ruby");
}
