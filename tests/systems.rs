//! The frame schedule's interactive systems fed synthetic input, without a window.

mod common;

use bevy_ecs::prelude::*;
use glam::Vec2;
use phong::camera::CameraInput;
use phong::ecs::components::{Camera, CameraRig, FrameInput, Playback, SceneClock};
use phong::ecs::{add_interactive_systems, frame_schedule, spawn::sync_scene};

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
    };
    schedule.run(world);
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
fn the_clock_runs_with_frame_time_unless_paused_and_only_in_animated_scenes() {
    let (mut world, mut schedule) = world_of("scenes/animated_cornell_box.ron");
    let clock = |world: &World| world.resource::<SceneClock>().seconds;
    run_frame(&mut world, &mut schedule, CameraInput::default(), 0.5);
    assert_eq!(clock(&world), 0.5);
    world.resource_mut::<Playback>().speed = 2.0;
    run_frame(&mut world, &mut schedule, CameraInput::default(), 0.5);
    assert_eq!(clock(&world), 1.5);
    world.resource_mut::<Playback>().paused = true;
    run_frame(&mut world, &mut schedule, CameraInput::default(), 0.5);
    assert_eq!(clock(&world), 1.5);
    let light = |world: &mut World| {
        world
            .query::<(&Name, &phong::ecs::components::Transform)>()
            .iter(world)
            .find(|(n, _)| n.as_str() == "light 0")
            .unwrap()
            .1
            .translation
    };
    let paused_at = light(&mut world);
    world.resource_mut::<Playback>().paused = false;
    run_frame(&mut world, &mut schedule, CameraInput::default(), 0.5);
    assert_ne!(light(&mut world), paused_at, "the light orbits again");

    let (mut still, mut schedule) = world_of("scenes/cornell_box.ron");
    run_frame(&mut still, &mut schedule, CameraInput::default(), 0.5);
    assert_eq!(clock(&still), 0.0, "a still scene has no clock work");
}
