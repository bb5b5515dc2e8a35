//! Animation curves: closed-form functions of scene time, as plain serde data read from RON
//! scene files, and their evaluation into a [`Transform`].
//!
//! Owns the curves and how they are evaluated. It knows nothing of files, the World's systems or
//! wgpu.
//!
//! A viewer may run for a year, and f32 seconds step by 2 s by then, so time stays f64: each
//! curve wraps it by its own period before taking an angle or a segment, and the pose is worked
//! in f64 until the final transform is rounded to f32.

use std::f64::consts::TAU;

use glam::{DQuat, DVec3};
use serde::Deserialize;

use crate::ecs::components::Transform;

/// One curve of an object's transform. An object's animations apply in order, each to the
/// result of the one before. θ is the angle of the cycle at time t: 2π·(t / period) + phase.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum Animation {
    /// Moves the translation around a circle: center + R(axis, θ)·(radius·u0), where u0 is the
    /// unit vector perpendicular to axis that glam's `any_orthonormal_vector` picks, so the
    /// start point depends on the axis alone. Replaces the translation.
    Orbit {
        center: [f32; 3],
        axis: [f32; 3],
        radius: f32,
        period: f64,
        #[serde(default)]
        phase_degrees: f64,
    },
    /// Turns about `axis` through `pivot`, a point of the object's own space (its origin by
    /// default): rotation = Q(axis, θ) · rotation, and the translation swings so the pivot
    /// stays put. Parts of one OBJ share the file's origin, so a part spins in place about its
    /// own centre given as the pivot.
    Spin {
        axis: [f32; 3],
        period: f64,
        #[serde(default)]
        phase_degrees: f64,
        #[serde(default)]
        pivot: [f32; 3],
    },
    /// translation += normalize(direction) · amplitude · sin(θ).
    Oscillate {
        direction: [f32; 3],
        amplitude: f32,
        period: f64,
        #[serde(default)]
        phase_degrees: f64,
    },
    Keyframes(Keyframes),
}

/// Key poses at `times` (strictly increasing; the first may be after 0). Each channel given
/// holds one value per time and replaces that part of the transform; the others are left alone.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Keyframes {
    pub times: Vec<f64>,
    #[serde(default)]
    pub translations: Option<Vec<[f32; 3]>>,
    /// Interpolated along the shortest arc between neighbouring keys.
    #[serde(default)]
    pub rotations: Option<Vec<KeyRotation>>,
    #[serde(default)]
    pub scales: Option<Vec<[f32; 3]>>,
    #[serde(default)]
    pub interpolation: Interpolation,
    #[serde(default)]
    pub repeat: Repeat,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct KeyRotation {
    pub axis: [f32; 3],
    pub degrees: f32,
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

/// `base` with each animation applied in order at `time` seconds.
pub fn apply(animations: &[Animation], base: &Transform, time: f64) -> Transform {
    apply_exact(animations, base, time).into()
}

/// Like [`apply`], with the pose kept in f64: the closed form the engine's f32 result is
/// rounded from, which the drift report measures against.
pub fn apply_exact(animations: &[Animation], base: &Transform, time: f64) -> ExactPose {
    let mut pose = ExactPose::from(base);
    for animation in animations {
        animation.apply_to(&mut pose, time);
    }
    pose
}

impl Animation {
    /// Every reason the animation cannot be evaluated, each naming the field.
    pub fn validate(&self) -> Vec<String> {
        let mut problems = Vec::new();
        let mut check = |ok: bool, message: String| {
            if !ok {
                problems.push(message);
            }
        };
        let (variant, period, phase_degrees) = match self {
            Animation::Orbit {
                center,
                axis,
                radius,
                period,
                phase_degrees,
            } => {
                check(
                    finite(center),
                    format!("Orbit.center {center:?} is not finite"),
                );
                check(
                    finite_non_zero(axis),
                    format!("Orbit.axis {axis:?} must be finite and non-zero"),
                );
                check(
                    radius.is_finite(),
                    format!("Orbit.radius {radius} is not finite"),
                );
                ("Orbit", *period, *phase_degrees)
            }
            Animation::Spin {
                axis,
                period,
                phase_degrees,
                pivot,
            } => {
                check(
                    finite_non_zero(axis),
                    format!("Spin.axis {axis:?} must be finite and non-zero"),
                );
                check(
                    pivot.iter().all(|v| v.is_finite()),
                    format!("Spin.pivot {pivot:?} is not finite"),
                );
                ("Spin", *period, *phase_degrees)
            }
            Animation::Oscillate {
                direction,
                amplitude,
                period,
                phase_degrees,
            } => {
                check(
                    finite_non_zero(direction),
                    format!("Oscillate.direction {direction:?} must be finite and non-zero"),
                );
                check(
                    amplitude.is_finite(),
                    format!("Oscillate.amplitude {amplitude} is not finite"),
                );
                ("Oscillate", *period, *phase_degrees)
            }
            Animation::Keyframes(keys) => return keys.validate(),
        };
        check(
            period.is_finite() && period > 0.0,
            format!("{variant}.period {period} must be finite and greater than 0"),
        );
        check(
            phase_degrees.is_finite(),
            format!("{variant}.phase_degrees {phase_degrees} is not finite"),
        );
        problems
    }

    fn apply_to(&self, pose: &mut ExactPose, time: f64) {
        match self {
            Animation::Orbit {
                center,
                axis,
                radius,
                period,
                phase_degrees,
            } => {
                let axis = unit(axis);
                let start = axis.any_orthonormal_vector() * f64::from(*radius);
                let turn = DQuat::from_axis_angle(axis, cycle_angle(time, *period, *phase_degrees));
                pose.translation = dvec(center) + turn * start;
            }
            Animation::Spin {
                axis,
                period,
                phase_degrees,
                pivot,
            } => {
                let angle = cycle_angle(time, *period, *phase_degrees);
                let turn = DQuat::from_axis_angle(unit(axis), angle);
                let pivot = pose.translation + pose.rotation * (pose.scale * dvec(pivot));
                pose.translation = pivot + turn * (pose.translation - pivot);
                pose.rotation = turn * pose.rotation;
            }
            Animation::Oscillate {
                direction,
                amplitude,
                period,
                phase_degrees,
            } => {
                let angle = cycle_angle(time, *period, *phase_degrees);
                pose.translation += unit(direction) * f64::from(*amplitude) * angle.sin();
            }
            Animation::Keyframes(keys) => keys.apply_to(pose, time),
        }
    }
}

impl Keyframes {
    fn validate(&self) -> Vec<String> {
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

    fn apply_to(&self, pose: &mut ExactPose, time: f64) {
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
        DQuat::from_axis_angle(unit(&self.axis), f64::from(self.degrees).to_radians())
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

/// The angle of a cycle at `time`. The remainder of time by period is exact in floating point,
/// so the angle is as good after a billion periods as in the first.
fn cycle_angle(time: f64, period: f64, phase_degrees: f64) -> f64 {
    TAU * (time.rem_euclid(period) / period) + phase_degrees.to_radians()
}

/// A [`Transform`] in f64, while animations are applied to it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactPose {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

impl From<&Transform> for ExactPose {
    fn from(transform: &Transform) -> Self {
        Self {
            translation: transform.translation.as_dvec3(),
            rotation: transform.rotation.as_dquat(),
            scale: transform.scale.as_dvec3(),
        }
    }
}

impl From<ExactPose> for Transform {
    fn from(pose: ExactPose) -> Self {
        Self {
            translation: pose.translation.as_vec3(),
            rotation: pose.rotation.as_quat(),
            scale: pose.scale.as_vec3(),
        }
    }
}

fn dvec(v: &[f32; 3]) -> DVec3 {
    DVec3::from_array(v.map(f64::from))
}

/// Normalised in f64, where even a subnormal f32 axis has a length.
fn unit(v: &[f32; 3]) -> DVec3 {
    dvec(v).normalize()
}

fn finite(v: &[f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn finite_non_zero(v: &[f32; 3]) -> bool {
    finite(v) && v.iter().any(|x| *x != 0.0)
}

#[cfg(test)]
mod tests {
    use glam::{Quat, Vec3};

    use super::*;

    #[test]
    fn spin_about_a_pivot_keeps_the_pivot_in_place() {
        let base = Transform {
            translation: glam::Vec3::new(2.0, 0.0, 0.0),
            scale: glam::Vec3::splat(2.0),
            ..Transform::default()
        };
        let spin = Animation::Spin {
            axis: [0.0, 1.0, 0.0],
            period: 4.0,
            phase_degrees: 0.0,
            pivot: [1.0, 0.0, 0.0],
        };
        let turned = apply(&[spin], &base, 1.0);
        let pivot = glam::Vec3::new(1.0, 0.0, 0.0);
        let before = base.matrix().transform_point3(pivot);
        let after = turned.matrix().transform_point3(pivot);
        assert!((after - before).length() < 1e-6, "{before} -> {after}");
        // A quarter turn about y carries the object's origin from 2 units left of the pivot
        // to 2 units in front of it.
        let origin = turned.matrix().transform_point3(glam::Vec3::ZERO);
        assert!(
            (origin - glam::Vec3::new(4.0, 0.0, 2.0)).length() < 1e-6,
            "{origin}"
        );
    }

    fn parse(text: &str) -> Result<Animation, ron::error::SpannedError> {
        // The scene parser's options: a scene file reads exactly so.
        ron::Options::default()
            .with_default_extension(
                ron::extensions::Extensions::IMPLICIT_SOME
                    | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
            )
            .from_str(text)
    }

    fn assert_near(actual: Vec3, expected: DVec3, tolerance: f64) {
        let error = (actual.as_dvec3() - expected).length();
        assert!(error <= tolerance, "{actual} is {error:e} from {expected}");
    }

    fn assert_same(a: &Transform, b: &Transform, tolerance: f32) {
        let (a, b) = (a.matrix().to_cols_array(), b.matrix().to_cols_array());
        let error = a
            .iter()
            .zip(b)
            .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
        assert!(error <= tolerance, "{a:?} and {b:?} differ by {error:e}");
    }

    fn orbit(period: f64, phase_degrees: f64) -> Animation {
        Animation::Orbit {
            center: [1.0, 2.0, 3.0],
            axis: [0.0, 0.0, 2.0],
            radius: 0.5,
            period,
            phase_degrees,
        }
    }

    fn spin_about_y(period: f64) -> Animation {
        Animation::Spin {
            axis: [0.0, 1.0, 0.0],
            period,
            phase_degrees: 0.0,
            pivot: [0.0; 3],
        }
    }

    fn keys(times: &[f64], translations: &[[f32; 3]]) -> Keyframes {
        Keyframes {
            times: times.to_vec(),
            translations: Some(translations.to_vec()),
            rotations: None,
            scales: None,
            interpolation: Interpolation::Linear,
            repeat: Repeat::Loop,
        }
    }

    fn translation_at(keys: &Keyframes, time: f64) -> Vec3 {
        apply(
            &[Animation::Keyframes(keys.clone())],
            &Transform::default(),
            time,
        )
        .translation
    }

    /// The fraction of a period at a whole number of seconds, with no rounding before the last
    /// division: a period is mantissa·2^exponent, so the remainder can be worked in integers.
    fn exact_fraction(seconds: u64, period: f64) -> f64 {
        let bits = period.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i32 - 1075;
        let mantissa = u128::from((bits & ((1 << 52) - 1)) | (1 << 52));
        let scaled = u128::from(seconds) << -exponent;
        (scaled % mantissa) as f64 / mantissa as f64
    }

    #[test]
    fn orbit_lands_on_its_circle_at_quarter_turns() {
        let base = Transform {
            translation: Vec3::splat(10.0),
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

    #[test]
    fn spin_turns_by_its_angle_after_the_base_rotation() {
        let base = Transform {
            translation: Vec3::new(1.0, 2.0, 3.0),
            rotation: Quat::from_rotation_z(0.4),
            ..Transform::default()
        };
        let spin = Animation::Spin {
            axis: [0.0, 3.0, 0.0],
            period: 8.0,
            phase_degrees: 0.0,
            pivot: [0.0; 3],
        };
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

    #[test]
    fn oscillate_peaks_at_a_quarter_period() {
        let base = Transform::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let oscillate = [Animation::Oscillate {
            direction: [0.0, 0.0, 3.0],
            amplitude: 0.25,
            period: 2.0,
            phase_degrees: 0.0,
        }];
        let origin = DVec3::new(1.0, 2.0, 3.0);
        for (time, offset) in [(0.0, 0.0), (0.5, 0.25), (1.0, 0.0), (1.5, -0.25)] {
            let moved = apply(&oscillate, &base, time);
            assert_near(moved.translation, origin + DVec3::Z * offset, 1e-6);
        }
    }

    #[test]
    fn every_curve_repeats_after_whole_periods_even_a_million_of_them() {
        let period = 0.7;
        let curves = [
            orbit(period, 0.0),
            spin_about_y(period),
            Animation::Oscillate {
                direction: [1.0, 1.0, 0.0],
                amplitude: 2.0,
                period,
                phase_degrees: 30.0,
            },
            Animation::Keyframes(keys(
                &[0.2, 0.5, 0.9],
                &[[0.0; 3], [1.0, 2.0, 3.0], [-1.0, 0.0, 2.0]],
            )),
        ];
        let base = Transform::default();
        let time = 0.37;
        for curve in curves {
            let now = apply(std::slice::from_ref(&curve), &base, time);
            for k in [1.0, 7.0, 1000.0, 1e6] {
                let later = apply(std::slice::from_ref(&curve), &base, time + k * period);
                assert_same(&now, &later, 1e-6);
            }
        }
    }

    #[test]
    fn a_billion_seconds_in_the_pose_matches_the_closed_form() {
        let seconds = 1_000_000_000;
        let time = seconds as f64;
        let period = 0.7;
        let angle = TAU * exact_fraction(seconds, period);
        // 0.7 is no binary fraction: dividing time by it before wrapping would be 7e-7 rad off.
        assert!((cycle_angle(time, period, 0.0) - angle).abs() < 1e-12);

        let axis = DVec3::new(1.0, 2.0, 2.0) / 3.0;
        let center = DVec3::new(1.0, 2.0, 3.0);
        let u0 = axis.any_orthonormal_vector();
        let expected = center + 1.5 * (angle.cos() * u0 + angle.sin() * axis.cross(u0));
        let tilted = Animation::Orbit {
            center: [1.0, 2.0, 3.0],
            axis: [1.0, 2.0, 2.0],
            radius: 1.5,
            period,
            phase_degrees: 0.0,
        };
        let orbited = apply(&[tilted], &Transform::default(), time).translation;
        assert!(orbited.is_finite());
        assert_near(orbited, expected, 1e-6 * expected.length());

        let spun = apply(&[spin_about_y(period)], &Transform::default(), time).rotation;
        assert!(spun.is_finite());
        let x = DVec3::new(angle.cos(), 0.0, -angle.sin());
        assert_near(spun * Vec3::X, x, 1e-6);
    }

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
        let turn = |end: f32| Keyframes {
            rotations: Some(vec![about_y(0.0), about_y(end)]),
            translations: None,
            ..keys(&[0.0, 1.0], &[])
        };
        let base = Transform::from_translation(Vec3::new(1.0, 2.0, 3.0));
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
                assert_eq!(posed.translation, Vec3::new(1.0, 2.0, 3.0));
                assert_eq!(posed.scale, Vec3::new(2.0, 3.0, 4.0));
                assert_eq!(posed.rotation, base.rotation);
            }
        }
    }

    #[test]
    fn orbit_then_spin_moves_around_the_circle_and_turns() {
        let animations = [
            Animation::Orbit {
                center: [0.0, 1.0, 0.0],
                axis: [0.0, 1.0, 0.0],
                radius: 2.0,
                period: 4.0,
                phase_degrees: 0.0,
            },
            spin_about_y(8.0),
        ];
        let posed = apply(&animations, &Transform::default(), 1.0);
        let u0 = DVec3::Y.any_orthonormal_vector();
        assert_near(posed.translation, DVec3::Y + 2.0 * DVec3::Y.cross(u0), 1e-6);
        let angle = std::f64::consts::FRAC_PI_4;
        assert_near(
            posed.rotation * Vec3::X,
            DVec3::new(angle.cos(), 0.0, -angle.sin()),
            1e-6,
        );
    }

    #[test]
    fn validation_names_every_bad_field() {
        let cases = [
            (
                Animation::Orbit {
                    center: [0.0, f32::NAN, 0.0],
                    axis: [0.0; 3],
                    radius: f32::INFINITY,
                    period: 0.0,
                    phase_degrees: f64::NAN,
                },
                vec![
                    "Orbit.center [0.0, NaN, 0.0] is not finite",
                    "Orbit.axis [0.0, 0.0, 0.0] must be finite and non-zero",
                    "Orbit.radius inf is not finite",
                    "Orbit.period 0 must be finite and greater than 0",
                    "Orbit.phase_degrees NaN is not finite",
                ],
            ),
            (
                Animation::Spin {
                    axis: [0.0, f32::NAN, 1.0],
                    period: f64::INFINITY,
                    phase_degrees: 0.0,
                    pivot: [0.0; 3],
                },
                vec![
                    "Spin.axis [0.0, NaN, 1.0] must be finite and non-zero",
                    "Spin.period inf must be finite and greater than 0",
                ],
            ),
            (
                Animation::Oscillate {
                    direction: [0.0; 3],
                    amplitude: f32::NAN,
                    period: -1.0,
                    phase_degrees: 0.0,
                },
                vec![
                    "Oscillate.direction [0.0, 0.0, 0.0] must be finite and non-zero",
                    "Oscillate.amplitude NaN is not finite",
                    "Oscillate.period -1 must be finite and greater than 0",
                ],
            ),
            (
                Animation::Keyframes(Keyframes {
                    rotations: Some(vec![
                        KeyRotation {
                            axis: [0.0; 3],
                            degrees: 10.0,
                        },
                        KeyRotation {
                            axis: [1.0, 0.0, 0.0],
                            degrees: f32::NAN,
                        },
                    ]),
                    scales: Some(vec![[1.0; 3], [1.0, f32::INFINITY, 1.0], [1.0; 3]]),
                    ..keys(&[0.0, 1.0, 1.0, f64::NAN], &[[0.0; 3], [1.0; 3]])
                }),
                vec![
                    "Keyframes.times[3] NaN is not finite",
                    "Keyframes.times[2] 1 is not after times[1] 1: times must be strictly increasing",
                    "Keyframes.translations has 2 values for 4 times",
                    "Keyframes.rotations has 2 values for 4 times",
                    "Keyframes.scales has 3 values for 4 times",
                    "Keyframes.scales[1] [1.0, inf, 1.0] is not finite",
                    "Keyframes.rotations[0].axis [0.0, 0.0, 0.0] must be finite and non-zero",
                    "Keyframes.rotations[1].degrees NaN is not finite",
                ],
            ),
            (
                Animation::Keyframes(Keyframes {
                    translations: None,
                    ..keys(&[], &[])
                }),
                vec![
                    "Keyframes.times is empty: at least one key is needed",
                    "Keyframes has no channel: give translations, rotations or scales",
                ],
            ),
        ];
        for (animation, expected) in cases {
            assert_eq!(animation.validate(), expected);
        }
        assert!(orbit(4.0, 0.0).validate().is_empty());
        assert!(
            Animation::Keyframes(keys(&[-1.0, 0.5], &[[0.0; 3], [1.0; 3]]))
                .validate()
                .is_empty()
        );
    }

    #[test]
    fn each_variant_reads_from_ron_as_a_scene_file_writes_it() {
        assert_eq!(
            parse("Orbit(center: (0, 1, 0), axis: (0, 1, 0), radius: 0.5, period: 4.0)").unwrap(),
            Animation::Orbit {
                center: [0.0, 1.0, 0.0],
                axis: [0.0, 1.0, 0.0],
                radius: 0.5,
                period: 4.0,
                phase_degrees: 0.0,
            }
        );
        assert_eq!(
            parse("Spin(axis: (0, 0, 1), period: 2, phase_degrees: 45)").unwrap(),
            Animation::Spin {
                axis: [0.0, 0.0, 1.0],
                period: 2.0,
                phase_degrees: 45.0,
                pivot: [0.0; 3],
            }
        );
        assert_eq!(
            parse("Oscillate(direction: (1, 0, 0), amplitude: 0.1, period: 0.5)").unwrap(),
            Animation::Oscillate {
                direction: [1.0, 0.0, 0.0],
                amplitude: 0.1,
                period: 0.5,
                phase_degrees: 0.0,
            }
        );
        assert_eq!(
            parse("Keyframes(times: [0, 1, 2], translations: [(0,0,0), (1,0,0), (0,0,0)])")
                .unwrap(),
            Animation::Keyframes(keys(
                &[0.0, 1.0, 2.0],
                &[[0.0; 3], [1.0, 0.0, 0.0], [0.0; 3]]
            ))
        );
        let every_field = "Keyframes(
            times: [-1, 2.5],
            rotations: [(axis: (0, 1, 0), degrees: 0), (axis: (0, 1, 0), degrees: 90)],
            scales: [(1, 1, 1), (2, 2, 2)],
            interpolation: Smooth,
            repeat: Clamp,
        )";
        assert_eq!(
            parse(every_field).unwrap(),
            Animation::Keyframes(Keyframes {
                times: vec![-1.0, 2.5],
                translations: None,
                rotations: Some(vec![
                    KeyRotation {
                        axis: [0.0, 1.0, 0.0],
                        degrees: 0.0,
                    },
                    KeyRotation {
                        axis: [0.0, 1.0, 0.0],
                        degrees: 90.0,
                    },
                ]),
                scales: Some(vec![[1.0; 3], [2.0; 3]]),
                interpolation: Interpolation::Smooth,
                repeat: Repeat::Clamp,
            })
        );
        for (misspelt, field) in [
            ("Spin(axis: (0, 0, 1), period: 2, phase: 45)", "`phase`"),
            (
                "Keyframes(times: [0], translation: [(0, 0, 0)])",
                "`translation`",
            ),
        ] {
            let error = parse(misspelt).unwrap_err().to_string();
            assert!(error.contains(field), "{error}");
        }
    }
}
