//! The systems every frame runs, each a small function whose query says what it touches.

use bevy_ecs::prelude::*;

use super::components::*;
use crate::core::animation;
use crate::core::camera::ViewInfo;
use crate::core::transform::Transform;

/// Animated entities take their pose at the scene time. Runs only in scenes with animations,
/// and does work only when the clock moved (or an animation was edited).
pub fn animate(clock: Res<SceneClock>, mut animated: Query<(Ref<Animated>, &mut Transform)>) {
    let clock_moved = clock.is_changed();
    animated
        .par_iter_mut()
        .for_each(|(animation, mut transform)| {
            if clock_moved || animation.is_changed() {
                transform.set_if_neq(animation::apply(
                    &animation.animations,
                    &animation.base,
                    clock.seconds,
                ));
            }
        });
}

/// An animated camera takes its pose at the scene time, as animated entities do; a moment with
/// no view (eye on target) shows the scene's camera, so every frame is a function of its time
/// alone. In the viewer the rig is moved with it, so that when time stops the user takes the
/// camera from where it is.
pub fn animate_camera(
    clock: Res<SceneClock>,
    mut cameras: Query<(Ref<AnimatedCamera>, &SceneCamera, &mut Camera)>,
    rig: Option<ResMut<CameraRig>>,
) {
    let Ok((animation, scene, mut camera)) = cameras.single_mut() else {
        return;
    };
    if !(clock.is_changed() || animation.is_changed()) {
        return;
    }
    let posed = animation.pose(&scene.0, clock.seconds).unwrap_or(scene.0);
    camera.set_if_neq(posed);
    if let Some(mut rig) = rig {
        rig.0.place(posed.eye, posed.target);
    }
}

/// Markers sit where their light is.
pub fn follow_light_markers(
    lights: Query<&Transform, (With<Light>, Changed<Transform>)>,
    mut markers: Query<(&LightMarker, &mut Transform), Without<Light>>,
) {
    for (marker, mut transform) in &mut markers {
        if let Ok(light) = lights.get(marker.light) {
            transform.translation = light.translation;
        }
    }
}

/// Headlights shine the way the camera looks, and only while [`HeadlightsOn`] (if present) says
/// so. Written only where that changes the light.
pub fn aim_headlights(
    cameras: Query<&Camera>,
    switch: Option<Res<HeadlightsOn>>,
    mut headlights: Query<(&Headlight, &mut Light)>,
) {
    let Some(camera) = cameras.iter().next() else {
        return;
    };
    let on = switch.is_none_or(|switch| switch.0);
    let direction = crate::core::transform::unit_direction(camera.target - camera.eye).as_vec3();
    if !direction.is_finite() {
        return;
    }
    for (headlight, mut light) in &mut headlights {
        light.set_if_neq(headlight.light(direction, on));
    }
}

/// Model and normal matrices follow changed transforms. A transform that cannot be drawn is
/// reported once, when it becomes so, or arrives so in an animated part; a still part that
/// cannot be drawn was reported with the scene's warnings already (`scene::warnings`).
pub fn update_world_matrices(
    mut parts: Query<(&Name, &Transform, &mut WorldMatrices, Has<Animated>), Changed<Transform>>,
) {
    parts
        .par_iter_mut()
        .for_each(|(name, transform, mut matrices, animated)| {
            let updated = WorldMatrices::of(transform);
            // Spawning already stored the result, so a part that is singular from the start is
            // told apart by being new.
            if let Err(why) = updated.0
                && (matrices.0.is_ok() || (matrices.is_added() && animated))
            {
                log::warn!("'{name}' is not drawn: {why}");
            }
            matrices.set_if_neq(updated);
        });
}

/// Scene time follows the frame's elapsed time through the playback anchor, or the scripted
/// time. Written only when it moves, so a paused scene is not animated again.
pub fn advance_clock(
    input: Res<FrameInput>,
    playback: Res<Playback>,
    mut clock: ResMut<SceneClock>,
) {
    let seconds = input
        .scripted_time
        .unwrap_or_else(|| playback.scene_seconds(input.elapsed));
    clock.set_if_neq(SceneClock { seconds });
}

/// The user's input moves the camera through the rig; F frames every drawn part.
pub fn move_camera(
    input: Res<FrameInput>,
    mut rig: ResMut<CameraRig>,
    mut cameras: Query<&mut Camera>,
    meshes: Res<Meshes>,
    parts: Query<(&MeshId, &WorldMatrices), Without<LightMarker>>,
) {
    let Ok(mut camera) = cameras.single_mut() else {
        return;
    };
    let scene_bounds = if input.camera.frame_all {
        parts
            .iter()
            .filter_map(|(mesh, matrices)| {
                let model = matrices.0.as_ref().ok()?.model();
                meshes.0.get(mesh.0 as usize)?.bounds_under(model)
            })
            .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)))
    } else {
        None
    };
    let (width, height) = input.viewport;
    let view = ViewInfo {
        fov_y_degrees: camera.fov_y_degrees,
        aspect: width as f32 / height.max(1) as f32,
        viewport_height_px: height as f32,
        scene_bounds,
    };
    rig.0.update(&input.camera, input.dt, &view);
    let moved = Camera {
        eye: rig.0.eye(),
        target: rig.0.target(),
        up: rig.0.up(),
        ..*camera
    };
    camera.set_if_neq(moved);
}
