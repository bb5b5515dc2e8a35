//! The systems every frame runs, each a small function whose query says what it touches.

use bevy_ecs::prelude::*;

use super::components::*;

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
