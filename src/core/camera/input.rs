//! What the user did since the last update, in window terms, and which way drags turn.

use glam::{Vec2, Vec3};

/// What the user did since the last update, in window terms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraInput {
    /// Pixels dragged with the left button (x right, y down).
    pub orbit_drag: Vec2,
    /// Pixels dragged with the right or middle button (x right, y down).
    pub pan_drag: Vec2,
    /// Mouse-wheel lines; positive zooms in.
    pub zoom_steps: f32,
    /// Movement keys held: x right, y up, z forward, each -1..=1.
    pub fly_move: Vec3,
    pub frame_all: bool,
    pub reset: bool,
    pub toggle_fly: bool,
}

impl CameraInput {
    /// A non-finite value (a driver glitch, a delta divided by a zero-length frame) counts as no
    /// input, so nothing downstream ever sees NaN or infinity.
    pub(super) fn sanitized(&self) -> Self {
        Self {
            orbit_drag: if self.orbit_drag.is_finite() {
                self.orbit_drag
            } else {
                Vec2::ZERO
            },
            pan_drag: if self.pan_drag.is_finite() {
                self.pan_drag
            } else {
                Vec2::ZERO
            },
            zoom_steps: if self.zoom_steps.is_finite() {
                self.zoom_steps
            } else {
                0.0
            },
            // Holding two keys at once must not fly faster than holding one.
            fly_move: if self.fly_move.is_finite() {
                self.fly_move
                    .clamp(Vec3::NEG_ONE, Vec3::ONE)
                    .clamp_length_max(1.0)
            } else {
                Vec3::ZERO
            },
            ..*self
        }
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CameraMode {
    /// Drags turn the camera about the target.
    #[default]
    Orbit,
    /// Drags turn the view about the eye; the movement keys move the eye.
    Fly,
}
