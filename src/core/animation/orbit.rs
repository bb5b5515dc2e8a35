//! Orbit: the translation travels a circle.

use glam::DQuat;
use serde::Deserialize;

use super::{ExactPose, check_cycle, cycle_angle, dvec, finite, finite_non_zero, unit};

/// Moves the translation around a circle: center + R(axis, θ)·(radius·u0), where u0 is the unit
/// vector perpendicular to axis that glam's `any_orthonormal_vector` picks, so the start point
/// depends on the axis alone. Replaces the translation.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Orbit {
    pub center: [f64; 3],
    pub axis: [f64; 3],
    pub radius: f64,
    pub period: f64,
    #[serde(default)]
    pub phase_degrees: f64,
}

impl Orbit {
    /// Every reason the curve cannot be evaluated, each naming the field.
    pub fn validate(&self) -> Vec<String> {
        let mut problems = Vec::new();
        if !finite(&self.center) {
            problems.push(format!("Orbit.center {:?} is not finite", self.center));
        }
        if !finite_non_zero(&self.axis) {
            problems.push(format!(
                "Orbit.axis {:?} must be finite and non-zero",
                self.axis
            ));
        }
        if !self.radius.is_finite() {
            problems.push(format!("Orbit.radius {} is not finite", self.radius));
        }
        problems.extend(check_cycle("Orbit", self.period, self.phase_degrees));
        problems
    }

    pub fn apply(&self, pose: &mut ExactPose, time: f64) {
        let axis = unit(&self.axis);
        let start = axis.any_orthonormal_vector() * self.radius;
        let turn = DQuat::from_axis_angle(axis, cycle_angle(time, self.period, self.phase_degrees));
        pose.translation = dvec(&self.center) + turn * start;
    }

    /// How far the orbit carries the translation from its centre.
    pub fn reach(&self) -> f64 {
        self.radius.abs()
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Quat, Vec3};

    use super::super::apply;
    use super::super::test_support::{assert_near, orbit};
    use crate::core::transform::Transform;

    #[test]
    fn orbit_lands_on_its_circle_at_quarter_turns() {
        let base = Transform {
            translation: DVec3::splat(10.0),
            rotation: Quat::from_rotation_x(0.3),
            scale: Vec3::splat(2.0),
        };
        let center = DVec3::new(1.0, 2.0, 3.0);
        let u0 = DVec3::Z.any_orthonormal_vector();
        // A positive turn about z carries u0 to z × u0.
        let v0 = DVec3::Z.cross(u0);
        for (time, expected) in [
            (0.0, center + 0.5 * u0),
            (1.0, center + 0.5 * v0),
            (2.0, center - 0.5 * u0),
            (3.0, center - 0.5 * v0),
        ] {
            let moved = apply(&[orbit(4.0, 0.0)], &base, time);
            assert_near(moved.translation, expected, 1e-6);
            assert_eq!((moved.rotation, moved.scale), (base.rotation, base.scale));
        }
        assert_near(
            apply(&[orbit(4.0, 90.0)], &base, 0.0).translation,
            center + 0.5 * v0,
            1e-6,
        );
    }
}
