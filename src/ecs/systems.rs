//! The systems every frame runs, each a small function whose query says what it touches.

use bevy_ecs::prelude::*;

use super::components::*;

/// Animated entities take their pose at the scene time. Runs only in scenes with animations,
/// and does work only when the clock moved (or an animation was edited).
pub fn animate(clock: Res<SceneClock>, mut animated: Query<(Ref<Animated>, &mut Transform)>) {
    for (animation, mut transform) in &mut animated {
        if clock.is_changed() || animation.is_changed() {
            transform.set_if_neq(crate::animation::apply(
                &animation.animations,
                &animation.base,
                clock.seconds,
            ));
        }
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

/// Model and normal matrices follow changed transforms; a transform that cannot be drawn is
/// reported once, when it becomes so.
pub fn update_world_matrices(
    mut parts: Query<(&Name, &Transform, &mut WorldMatrices), Changed<Transform>>,
) {
    for (name, transform, mut matrices) in &mut parts {
        let updated = WorldMatrices::of(transform);
        if let (Err(why), Ok(_)) = (updated.0, matrices.0) {
            log::warn!("'{name}' is not drawn: {why}");
        }
        matrices.set_if_neq(updated);
    }
}

/// The world-space bounds of every drawn part (light markers left out), for framing the view.
pub fn scene_bounds(world: &mut World) -> Option<(glam::Vec3, glam::Vec3)> {
    let meshes = world.get_resource::<Meshes>()?.0.clone();
    let mut parts = world.query_filtered::<(&MeshId, &WorldMatrices), Without<LightMarker>>();
    parts
        .iter(world)
        .filter_map(|(mesh, matrices)| {
            let model = matrices.0.as_ref().ok()?.model;
            meshes.get(mesh.0 as usize)?.bounds_under(model)
        })
        .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)))
}
