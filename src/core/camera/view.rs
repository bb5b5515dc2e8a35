//! The camera's pose about its target and the geometry worked from it: view directions, the
//! eye, and what the window and the scene's bounds allow.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

/// What the controller needs to know about the window and the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewInfo {
    pub fov_y_degrees: f32,
    /// Width over height.
    pub aspect: f32,
    pub viewport_height_px: f32,
    /// The scene's axis-aligned bounds as (min, max); `None` for an empty scene.
    pub scene_bounds: Option<(DVec3, DVec3)>,
}

impl ViewInfo {
    fn tan_half_fov_y(&self) -> Option<f64> {
        let fov = f64::from(self.fov_y_degrees);
        (fov > 0.0 && fov < 180.0).then(|| (fov.to_radians() / 2.0).tan())
    }

    /// The height one pixel covers at `distance` from the eye.
    pub(super) fn pixel_height_at(&self, distance: f64) -> Option<f64> {
        let viewport_height = f64::from(self.viewport_height_px);
        let tan_half_fov_y = self.tan_half_fov_y()?;
        (viewport_height > 0.0).then(|| 2.0 * distance * tan_half_fov_y / viewport_height)
    }

    /// The smaller of the vertical and horizontal half-angles of the view, in radians.
    pub(super) fn narrowest_half_fov(&self) -> Option<f64> {
        let tan_half_y = self.tan_half_fov_y()?;
        let aspect = f64::from(self.aspect);
        (aspect > 0.0 && aspect.is_finite()).then(|| tan_half_y.min(tan_half_y * aspect).atan())
    }

    /// Centre and radius of the sphere through the corners of the scene bounds.
    pub(super) fn bounding_sphere(&self) -> Option<(DVec3, f64)> {
        let (min, max) = self.scene_bounds?;
        (min.is_finite() && max.is_finite() && min.cmple(max).all())
            .then(|| ((min + max) / 2.0, (max - min).length() / 2.0))
    }
}

/// A camera pose about a target: the eye sits `distance` behind `target` along the view
/// direction, which is turned `yaw` radians about the up axis from the initial view and
/// `pitch` radians above the horizontal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitPose {
    pub target: DVec3,
    pub yaw: f64,
    pub pitch: f64,
    pub distance: f64,
}

/// The directions yaw and pitch are measured in: `front` is the horizontal direction at yaw 0,
/// `left = up × front` the one a positive yaw turns toward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct UpBasis {
    pub(super) up: DVec3,
    pub(super) front: DVec3,
    pub(super) left: DVec3,
}

impl UpBasis {
    pub(super) fn forward(&self, yaw: f64, pitch: f64) -> DVec3 {
        let horizontal = self.front * yaw.cos() + self.left * yaw.sin();
        horizontal * pitch.cos() + self.up * pitch.sin()
    }

    /// forward × up, normalised; written out so it stays exact however steep the pitch.
    pub(super) fn right(&self, yaw: f64) -> DVec3 {
        self.front * yaw.sin() - self.left * yaw.cos()
    }

    /// Where the eye sits for `pose`: `distance` behind the target along the view.
    pub(super) fn eye_of(&self, pose: &OrbitPose) -> DVec3 {
        pose.target - self.forward(pose.yaw, pose.pitch) * pose.distance
    }

    pub(super) fn axes(&self, pose: &OrbitPose) -> ViewAxes {
        let forward = self.forward(pose.yaw, pose.pitch);
        let right = self.right(pose.yaw);
        ViewAxes {
            right,
            up: right.cross(forward),
            forward,
        }
    }
}

/// The pose's view directions: right, up on screen, forward.
pub(super) struct ViewAxes {
    pub(super) right: DVec3,
    pub(super) up: DVec3,
    pub(super) forward: DVec3,
}

/// The same direction as `angle`, within ±π: yaw keeps its precision however far the user
/// spins, and smoothing takes the short way round. Leaves an angle already in range untouched,
/// so constraining a pose twice changes nothing.
pub(super) fn wrap_angle(angle: f64) -> f64 {
    if angle.abs() <= PI {
        angle
    } else if angle.is_finite() {
        let turned = angle.rem_euclid(TAU);
        if turned > PI { turned - TAU } else { turned }
    } else {
        0.0
    }
}
