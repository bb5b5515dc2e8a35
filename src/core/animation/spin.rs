//! Spin: the object turns about an axis through a pivot.

use glam::DQuat;
use serde::Deserialize;

use super::{ExactPose, check_cycle, cycle_angle, dvec, finite, finite_non_zero, unit};

/// Turns about `axis` through `pivot`, a point of the object's own space (its origin by default):
/// rotation = Q(axis, θ) · rotation, and the translation swings so the pivot stays put. Parts of
/// one OBJ share the file's origin, so a part spins in place about its own centre given as the
/// pivot.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Spin {
    pub axis: [f64; 3],
    pub period: f64,
    #[serde(default)]
    pub phase_degrees: f64,
    #[serde(default)]
    pub pivot: [f64; 3],
}

impl Spin {
    /// A camera at `eye` going once round `target` about `up` in `period` seconds, starting
    /// where it stands: a turntable.
    pub fn turntable(eye: [f64; 3], target: [f64; 3], up: [f64; 3], period: f64) -> Self {
        Self {
            axis: up,
            period,
            phase_degrees: 0.0,
            pivot: (dvec(&target) - dvec(&eye)).into(),
        }
    }

    /// Every reason the curve cannot be evaluated, each naming the field.
    pub fn validate(&self) -> Vec<String> {
        let mut problems = Vec::new();
        if !finite_non_zero(&self.axis) {
            problems.push(format!(
                "Spin.axis {:?} must be finite and non-zero",
                self.axis
            ));
        }
        if !finite(&self.pivot) {
            problems.push(format!("Spin.pivot {:?} is not finite", self.pivot));
        }
        problems.extend(check_cycle("Spin", self.period, self.phase_degrees));
        problems
    }

    pub fn apply(&self, pose: &mut ExactPose, time: f64) {
        let angle = cycle_angle(time, self.period, self.phase_degrees);
        let turn = DQuat::from_axis_angle(unit(&self.axis), angle);
        // About the object's own origin (the usual spin) the translation stays as it is: what
        // the swing below gives then, to the bit, without the work.
        if self.pivot != [0.0; 3] {
            let pivot = pose.translation + pose.rotation * (pose.scale * dvec(&self.pivot));
            pose.translation = pivot + turn * (pose.translation - pivot);
        }
        pose.rotation = turn * pose.rotation;
    }

    /// How far the swing about the pivot carries the translation: the pivot's distance from the
    /// object's origin.
    pub fn reach(&self) -> f64 {
        dvec(&self.pivot).length()
    }
}

#[cfg(test)]
mod tests {
    use glam::{DQuat, DVec3, Quat, Vec3};

    use super::super::test_support::{assert_near, spin_about_y};
    use super::super::{Animation, apply};
    use super::Spin;
    use crate::core::transform::Transform;

    #[test]
    fn spin_about_a_pivot_keeps_the_pivot_in_place() {
        let base = Transform {
            translation: DVec3::new(2.0, 0.0, 0.0),
            scale: Vec3::splat(2.0),
            ..Transform::default()
        };
        let spin = Animation::Spin(Spin {
            axis: [0.0, 1.0, 0.0],
            period: 4.0,
            phase_degrees: 0.0,
            pivot: [1.0, 0.0, 0.0],
        });
        let turned = apply(&[spin], &base, 1.0);
        let pivot = DVec3::new(1.0, 0.0, 0.0);
        let before = base.matrix().transform_point3(pivot);
        let after = turned.matrix().transform_point3(pivot);
        assert!((after - before).length() < 1e-6, "{before} -> {after}");
        // A quarter turn about y carries the object's origin from 2 units left of the pivot
        // to 2 units in front of it.
        let origin = turned.matrix().transform_point3(DVec3::ZERO);
        assert!(
            (origin - DVec3::new(4.0, 0.0, 2.0)).length() < 1e-6,
            "{origin}"
        );
    }

    #[test]
    fn spin_turns_by_its_angle_after_the_base_rotation() {
        let base = Transform {
            translation: DVec3::new(1.0, 2.0, 3.0),
            rotation: Quat::from_rotation_z(0.4),
            ..Transform::default()
        };
        let spin = Animation::Spin(Spin {
            axis: [0.0, 3.0, 0.0],
            period: 8.0,
            phase_degrees: 0.0,
            pivot: [0.0; 3],
        });
        let turned = apply(&[spin], &base, 1.0);
        let angle = std::f64::consts::FRAC_PI_4;
        let v = DVec3::new(0.3, -0.5, 0.8);
        let expected = DQuat::from_rotation_y(angle) * (DQuat::from_rotation_z(0.4) * v);
        assert_near(turned.rotation * v.as_vec3(), expected, 1e-6);
        assert_eq!(turned.translation, base.translation);
        let x = DVec3::new(angle.cos(), 0.0, -angle.sin());
        assert_near(
            apply(&[spin_about_y(8.0)], &Transform::default(), 1.0).rotation * Vec3::X,
            x,
            1e-6,
        );
    }

    /// Any finite non-zero axis is a direction, however far its length is from an f64's range.
    #[test]
    fn an_axis_of_any_finite_length_turns_as_its_direction() {
        for y in [1e-200, 5e-324, 1e300, f64::MAX] {
            let spin = Animation::Spin(Spin {
                axis: [0.0, y, 0.0],
                period: 8.0,
                phase_degrees: 0.0,
                pivot: [0.0; 3],
            });
            assert!(spin.validate().is_empty(), "{y}");
            let angle = std::f64::consts::FRAC_PI_4;
            let x = DVec3::new(angle.cos(), 0.0, -angle.sin());
            let turned = apply(&[spin], &Transform::default(), 1.0);
            assert_near(turned.rotation * Vec3::X, x, 1e-6);
        }
    }
}
