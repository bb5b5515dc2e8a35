//! How strongly input moves the camera, and the limits it moves within.

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerSettings {
    pub orbit_radians_per_pixel: f64,
    /// Target movement per drag, in visible heights (at the target's distance) per viewport
    /// height: 1 keeps the point under the cursor under it.
    pub pan_speed: f64,
    /// What the distance is multiplied by per wheel line, so zoom is exponential in distance.
    pub zoom_per_step: f64,
    pub min_distance: f64,
    pub max_distance: f64,
    /// Just short of a quarter turn, so the view never flips over the poles.
    pub pitch_limit_radians: f64,
    /// How long the shown camera takes to cover half the way to the goal; 0 snaps.
    pub smoothing_half_life_seconds: f64,
    /// Fly speed in scene radii (the bounding sphere's, or the home distance without bounds),
    /// so a room and a city take the same time to cross.
    pub fly_radii_per_second: f64,
}

impl Default for ControllerSettings {
    fn default() -> Self {
        Self {
            orbit_radians_per_pixel: 0.005,
            pan_speed: 1.0,
            zoom_per_step: 0.9,
            min_distance: 0.01,
            max_distance: 1e5,
            pitch_limit_radians: 89f64.to_radians(),
            smoothing_half_life_seconds: 0.08,
            fly_radii_per_second: 1.0,
        }
    }
}
