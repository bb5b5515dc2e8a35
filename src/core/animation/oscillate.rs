//! Oscillate: the translation swings back and forth along a line.

use serde::Deserialize;

use super::{ExactPose, check_cycle, cycle_angle, finite_non_zero, unit};

/// translation += normalize(direction) · amplitude · sin(θ).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Oscillate {
    pub direction: [f64; 3],
    pub amplitude: f64,
    pub period: f64,
    #[serde(default)]
    pub phase_degrees: f64,
}

impl Oscillate {
    /// Every reason the curve cannot be evaluated, each naming the field.
    pub fn validate(&self) -> Vec<String> {
        let mut problems = Vec::new();
        if !finite_non_zero(&self.direction) {
            problems.push(format!(
                "Oscillate.direction {:?} must be finite and non-zero",
                self.direction
            ));
        }
        if !self.amplitude.is_finite() {
            problems.push(format!(
                "Oscillate.amplitude {} is not finite",
                self.amplitude
            ));
        }
        problems.extend(check_cycle("Oscillate", self.period, self.phase_degrees));
        problems
    }

    pub fn apply(&self, pose: &mut ExactPose, time: f64) {
        let angle = cycle_angle(time, self.period, self.phase_degrees);
        pose.translation += unit(&self.direction) * self.amplitude * angle.sin();
    }

    /// How far the swing carries the translation from its rest point.
    pub fn reach(&self) -> f64 {
        self.amplitude.abs()
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::super::test_support::assert_near;
    use super::super::{Animation, apply};
    use super::Oscillate;
    use crate::core::transform::Transform;

    #[test]
    fn oscillate_peaks_at_a_quarter_period() {
        let base = Transform::from_translation(DVec3::new(1.0, 2.0, 3.0));
        let oscillate = [Animation::Oscillate(Oscillate {
            direction: [0.0, 0.0, 3.0],
            amplitude: 0.25,
            period: 2.0,
            phase_degrees: 0.0,
        })];
        let origin = DVec3::new(1.0, 2.0, 3.0);
        for (time, offset) in [(0.0, 0.0), (0.5, 0.25), (1.0, 0.0), (1.5, -0.25)] {
            let moved = apply(&oscillate, &base, time);
            assert_near(moved.translation, origin + DVec3::Z * offset, 1e-6);
        }
    }
}
