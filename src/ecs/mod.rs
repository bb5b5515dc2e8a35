//! The World: components (plain data), bringing a World in step with a loaded scene, and the
//! systems that keep derived data current.
//!
//! Owns entity data and its change flow. It reads loaded assets but never files, and knows
//! nothing of wgpu: the renderer adds its own systems after these.

pub mod components;
pub mod sync;
pub mod systems;

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::ScheduleLabel;

use crate::assets::LoadedScene;

/// A new World holding `scene`.
pub fn scene_world(scene: &LoadedScene) -> World {
    let mut world = World::new();
    sync::sync_scene(&mut world, scene);
    world
}

/// The schedule run once per frame.
#[derive(ScheduleLabel, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Frame;

/// Systems that derive the data the renderer reads, in order.
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Propagate;

/// Systems that turn the frame's input into camera and clock changes, before [`Propagate`].
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct Interact;

/// Puts the interactive camera rig where the scene's camera is (nothing if it has none).
pub fn rig_from_scene_camera(world: &mut World) {
    if let Some(camera) = world
        .query::<&components::Camera>()
        .iter(world)
        .next()
        .copied()
    {
        world.insert_resource(components::CameraRig::from_camera(&camera));
    }
}

/// The viewer's L key: turns the headlights off, or on again, and returns whether they shine
/// now. A scene that declares none gets the default headlight (`scene::HeadlightDesc`) for as
/// long as it is open, beside its own lights, where the shader has room for another light.
pub fn toggle_headlight(world: &mut World) -> bool {
    let has_one = world
        .query::<&components::Headlight>()
        .iter(world)
        .next()
        .is_some();
    let shining = world
        .get_resource::<components::HeadlightsOn>()
        .is_none_or(|on| on.0);
    if has_one {
        world.insert_resource(components::HeadlightsOn(!shining));
        return !shining;
    }
    let lights = world.query::<&components::Light>().iter(world).count();
    if lights >= crate::core::lighting::MAX_LIGHTS {
        log::warn!(
            "no headlight: the scene has {lights} lights already, as many as the shader takes"
        );
        return false;
    }
    let colour_mode = world
        .get_resource::<components::SceneLook>()
        .map_or_else(Default::default, |look| look.color);
    let desc = crate::scene::HeadlightDesc::default();
    let linear = |written: crate::scene::Rgb| colour_mode.linear(written.into());
    let headlight = components::Headlight {
        ambient: linear(desc.ambient),
        diffuse: linear(desc.diffuse),
        specular: linear(desc.specular),
    };
    // Aimed by `aim_headlights` before it is drawn.
    world.spawn((
        Name::new("headlight"),
        headlight,
        headlight.light(glam::Vec3::NEG_Z, true),
        crate::core::transform::Transform::default(),
    ));
    world.insert_resource(components::HeadlightsOn(true));
    true
}

/// Adds the interactive systems (camera and clock); the viewer runs them, `phong render` does
/// not. They run only where their resources exist, the clock only in animated scenes.
pub fn add_interactive_systems(schedule: &mut Schedule) {
    schedule.add_systems(
        (
            systems::move_camera.run_if(resource_exists::<components::CameraRig>),
            systems::advance_clock
                .run_if(resource_exists::<components::Playback>)
                .run_if(is_animated),
        )
            .chain()
            .in_set(Interact)
            .before(Propagate),
    );
}

/// Whether anything in the World moves with scene time: an entity or the camera.
pub fn is_animated(
    entities: Query<(), With<components::Animated>>,
    cameras: Query<(), With<components::AnimatedCamera>>,
) -> bool {
    !entities.is_empty() || !cameras.is_empty()
}

/// The frame schedule with the scene systems in it. Its systems run one after another (they
/// form a chain, so a multi-threaded executor would only add hand-offs); the systems that touch
/// every entity split their own queries over the cores.
pub fn frame_schedule() -> Schedule {
    bevy_tasks::ComputeTaskPool::get_or_init(bevy_tasks::TaskPool::default);
    let mut schedule = Schedule::new(Frame);
    schedule.set_executor(bevy_ecs::schedule::SingleThreadedExecutor::new());
    schedule.add_systems(
        (
            systems::animate.run_if(any_with_component::<components::Animated>),
            systems::animate_camera.run_if(any_with_component::<components::AnimatedCamera>),
            systems::follow_light_markers,
            systems::aim_headlights.run_if(any_with_component::<components::Headlight>),
            systems::update_world_matrices,
        )
            .chain()
            .in_set(Propagate),
    );
    schedule
}
