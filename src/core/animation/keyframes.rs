//! Keyframes: poses at given times, interpolated between.

use glam::DQuat;
use serde::Deserialize;

use super::{ExactPose, dvec, finite, finite_non_zero, unit};

/// Key poses at `times` (strictly increasing; the first may be after 0). Each channel given
/// holds one value per time and replaces that part of the transform; the others are left alone.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Keyframes {
    pub times: Vec<f64>,
    #[serde(default)]
    pub translations: Option<Vec<[f64; 3]>>,
    /// Interpolated along the shortest arc between neighbouring keys.
    #[serde(default)]
    pub rotations: Option<Vec<KeyRotation>>,
    #[serde(default)]
    pub scales: Option<Vec<[f64; 3]>>,
    #[serde(default)]
    pub interpolation: Interpolation,
    #[serde(default)]
    pub repeat: Repeat,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KeyRotation {
    pub axis: [f64; 3],
    pub degrees: f64,
}

/// How a pose moves from one key to the next.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum Interpolation {
    #[default]
    Linear,
    /// Smoothstep on the segment parameter: the pose eases out of each key and into the next.
    Smooth,
}

/// What keyframes do outside `times[0]..=times.last()`.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum Repeat {
    /// Time wraps over the keys' span, so the last key is followed by the first.
    #[default]
    Loop,
    /// The first pose holds before the keys, the last after them.
    Clamp,
}

impl Keyframes {
    /// Every reason the keys cannot be evaluated, each naming the field.
    pub fn validate(&self) -> Vec<String> {
        let mut problems = Vec::new();
        let mut check = |ok: bool, message: String| {
            if !ok {
                problems.push(message);
            }
        };
        let times = &self.times;
        check(
            !times.is_empty(),
            "Keyframes.times is empty: at least one key is needed".into(),
        );
        for (i, time) in times.iter().enumerate() {
            check(
                time.is_finite(),
                format!("Keyframes.times[{i}] {time} is not finite"),
            );
        }
        for (i, pair) in times.windows(2).enumerate() {
            // A non-finite time is reported above; comparing it would only repeat that.
            if pair.iter().all(|t| t.is_finite()) {
                check(
                    pair[1] > pair[0],
                    format!(
                        "Keyframes.times[{}] {} is not after times[{i}] {}: times must be strictly increasing",
                        i + 1,
                        pair[1],
                        pair[0]
                    ),
                );
            }
        }
        let channels = [
            ("translations", self.translations.as_ref().map(Vec::len)),
            ("rotations", self.rotations.as_ref().map(Vec::len)),
            ("scales", self.scales.as_ref().map(Vec::len)),
        ];
        check(
            channels.iter().any(|(_, len)| len.is_some()),
            "Keyframes has no channel: give translations, rotations or scales".into(),
        );
        for (channel, len) in channels {
            if let Some(len) = len {
                check(
                    len == times.len(),
                    format!(
                        "Keyframes.{channel} has {len} values for {} times",
                        times.len()
                    ),
                );
            }
        }
        for (channel, values) in [
            ("translations", &self.translations),
            ("scales", &self.scales),
        ] {
            for (i, value) in values.iter().flatten().enumerate() {
                check(
                    finite(value),
                    format!("Keyframes.{channel}[{i}] {value:?} is not finite"),
                );
            }
        }
        for (i, rotation) in self.rotations.iter().flatten().enumerate() {
            check(
                finite_non_zero(&rotation.axis),
                format!(
                    "Keyframes.rotations[{i}].axis {:?} must be finite and non-zero",
                    rotation.axis
                ),
            );
            check(
                rotation.degrees.is_finite(),
                format!(
                    "Keyframes.rotations[{i}].degrees {} is not finite",
                    rotation.degrees
                ),
            );
        }
        problems
    }

    pub fn apply(&self, pose: &mut ExactPose, time: f64) {
        let (from, to, s) = self.segment(time);
        if let Some(translations) = &self.translations {
            pose.translation = dvec(&translations[from]).lerp(dvec(&translations[to]), s);
        }
        if let Some(rotations) = &self.rotations {
            pose.rotation = rotations[from].quat().slerp(rotations[to].quat(), s);
        }
        if let Some(scales) = &self.scales {
            pose.scale = dvec(&scales[from]).lerp(dvec(&scales[to]), s);
        }
    }

    /// The keys either side of `time` and how far the pose has moved from the first to the
    /// second (0 when it rests on a key).
    fn segment(&self, time: f64) -> (usize, usize, f64) {
        let first = self.times[0];
        let last = self.times[self.times.len() - 1];
        let local = match self.repeat {
            Repeat::Loop if last > first => (time - first).rem_euclid(last - first) + first,
            _ => time.clamp(first, last),
        };
        let to = self.times.partition_point(|&key| key <= local);
        // Past every key only on the last one, and before them all only for a NaN time: either
        // way the pose rests on a key.
        if to == 0 || to == self.times.len() {
            let key = to.saturating_sub(1);
            return (key, key, 0.0);
        }
        let from = to - 1;
        let s = (local - self.times[from]) / (self.times[to] - self.times[from]);
        (from, to, self.interpolation.ease(s))
    }
}

impl KeyRotation {
    fn quat(&self) -> DQuat {
        DQuat::from_axis_angle(unit(&self.axis), self.degrees.to_radians())
    }
}

impl Interpolation {
    fn ease(self, s: f64) -> f64 {
        match self {
            Interpolation::Linear => s,
            Interpolation::Smooth => s * s * (3.0 - 2.0 * s),
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Quat, Vec3};

    use super::super::test_support::{assert_near, keys, translation_at};
    use super::super::{Animation, apply};
    use super::*;
    use crate::core::transform::Transform;

    #[test]
    fn linear_keyframes_meet_halfway_and_smooth_ones_ease() {
        let mut line = keys(&[0.0, 2.0], &[[0.0; 3], [4.0, 2.0, -2.0]]);
        let end = DVec3::new(4.0, 2.0, -2.0);
        assert_near(translation_at(&line, 1.0), end * 0.5, 1e-6);
        assert_near(translation_at(&line, 0.5), end * 0.25, 1e-6);
        line.interpolation = Interpolation::Smooth;
        assert_near(translation_at(&line, 1.0), end * 0.5, 1e-6);
        // smoothstep(0.25) = 0.25²·(3 − 2·0.25)
        assert_near(translation_at(&line, 0.5), end * 0.15625, 1e-6);
    }

    #[test]
    fn looping_keyframes_wrap_and_clamped_ones_hold_their_ends() {
        let mut line = keys(&[1.0, 3.0], &[[0.0; 3], [2.0, 0.0, 0.0]]);
        for (time, x) in [(1.5, 0.5), (4.5, 1.5), (-0.5, 0.5), (3.0, 0.0), (0.5, 1.5)] {
            assert_near(translation_at(&line, time), DVec3::X * x, 1e-6);
        }
        line.repeat = Repeat::Clamp;
        for (time, x) in [
            (-5.0, 0.0),
            (0.5, 0.0),
            (2.0, 1.0),
            (3.0, 2.0),
            (100.0, 2.0),
        ] {
            assert_near(translation_at(&line, time), DVec3::X * x, 1e-6);
        }
    }

    #[test]
    fn key_rotations_slerp_along_the_shorter_arc() {
        let about_y = |degrees| KeyRotation {
            axis: [0.0, 1.0, 0.0],
            degrees,
        };
        let turn = |end: f64| Keyframes {
            rotations: Some(vec![about_y(0.0), about_y(end)]),
            translations: None,
            ..keys(&[0.0, 1.0], &[])
        };
        let base = Transform::from_translation(DVec3::new(1.0, 2.0, 3.0));
        for (end, halfway) in [(120.0, 60.0f64), (300.0, -30.0)] {
            let turned = apply(&[Animation::Keyframes(turn(end))], &base, 0.5);
            let radians = halfway.to_radians();
            let x = DVec3::new(radians.cos(), 0.0, -radians.sin());
            assert_near(turned.rotation * Vec3::X, x, 1e-6);
            assert_eq!(turned.translation, base.translation);
        }
    }

    #[test]
    fn a_single_key_is_a_constant_pose() {
        let base = Transform {
            rotation: Quat::from_rotation_x(0.3),
            ..Transform::default()
        };
        for repeat in [Repeat::Loop, Repeat::Clamp] {
            let pose = Animation::Keyframes(Keyframes {
                scales: Some(vec![[2.0, 3.0, 4.0]]),
                repeat,
                ..keys(&[5.0], &[[1.0, 2.0, 3.0]])
            });
            assert!(pose.validate().is_empty());
            for time in [-100.0, 0.0, 5.0, 7.5, 1e9] {
                let posed = apply(std::slice::from_ref(&pose), &base, time);
                assert_eq!(posed.translation, DVec3::new(1.0, 2.0, 3.0));
                assert_eq!(posed.scale, Vec3::new(2.0, 3.0, 4.0));
                assert_eq!(posed.rotation, base.rotation);
            }
        }
    }
}
