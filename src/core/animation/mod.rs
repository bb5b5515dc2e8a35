//! Animation curves: closed-form functions of scene time, as plain serde data read from RON
//! scene files, and their evaluation into a [`Transform`].
//!
//! Each curve is its own small type ([`Orbit`], [`Spin`], [`Oscillate`], [`Keyframes`]) with a
//! `validate` that names every bad field and an `apply` that poses an [`ExactPose`]; the
//! [`Animation`] enum is what a scene file lists. Nothing here knows files, the World or wgpu.
//!
//! A viewer may run for a year, and f32 seconds step by 2 s by then, so time stays f64: each
//! curve wraps it by its own period before taking an angle or a segment, and the pose is worked
//! in f64; only its rotation and scale are rounded to f32 at the end.

mod keyframes;
mod orbit;
mod oscillate;
mod spin;

use std::f64::consts::TAU;

use glam::{DQuat, DVec3};
use serde::Deserialize;

use crate::core::transform::Transform;
pub use keyframes::{Interpolation, KeyRotation, Keyframes, Repeat};
pub use orbit::Orbit;
pub use oscillate::Oscillate;
pub use spin::Spin;

/// One curve of an object's transform, as a scene file writes it (`Orbit(center: .., ..)`). An
/// object's animations apply in order, each to the result of the one before. θ is the angle of
/// the cycle at time t: 2π·(t / period) + phase.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Animation {
    Orbit(Orbit),
    Spin(Spin),
    Oscillate(Oscillate),
    Keyframes(Keyframes),
}

impl Animation {
    /// Every reason the animation cannot be evaluated, each naming the field.
    pub fn validate(&self) -> Vec<String> {
        match self {
            Animation::Orbit(orbit) => orbit.validate(),
            Animation::Spin(spin) => spin.validate(),
            Animation::Oscillate(oscillate) => oscillate.validate(),
            Animation::Keyframes(keys) => keys.validate(),
        }
    }

    fn apply(&self, pose: &mut ExactPose, time: f64) {
        match self {
            Animation::Orbit(orbit) => orbit.apply(pose, time),
            Animation::Spin(spin) => spin.apply(pose, time),
            Animation::Oscillate(oscillate) => oscillate.apply(pose, time),
            Animation::Keyframes(keys) => keys.apply(pose, time),
        }
    }
}

/// `base` with each animation applied in order at `time` seconds.
pub fn apply(animations: &[Animation], base: &Transform, time: f64) -> Transform {
    apply_exact(animations, base, time).into()
}

/// Like [`apply`], with the pose kept in f64: the closed form the engine's f32 result is
/// rounded from.
pub fn apply_exact(animations: &[Animation], base: &Transform, time: f64) -> ExactPose {
    let mut pose = ExactPose::from(base);
    for animation in animations {
        animation.apply(&mut pose, time);
    }
    pose
}

/// The checks every cyclic curve shares, named after its variant.
fn check_cycle(variant: &str, period: f64, phase_degrees: f64) -> Vec<String> {
    let mut problems = Vec::new();
    if !(period.is_finite() && period > 0.0) {
        problems.push(format!(
            "{variant}.period {period} must be finite and greater than 0"
        ));
    }
    if !phase_degrees.is_finite() {
        problems.push(format!(
            "{variant}.phase_degrees {phase_degrees} is not finite"
        ));
    }
    problems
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
            translation: transform.translation,
            rotation: transform.rotation.as_dquat(),
            scale: transform.scale.as_dvec3(),
        }
    }
}

impl From<ExactPose> for Transform {
    fn from(pose: ExactPose) -> Self {
        Self {
            translation: pose.translation,
            rotation: pose.rotation.as_quat(),
            scale: pose.scale.as_vec3(),
        }
    }
}

fn dvec(v: &[f64; 3]) -> DVec3 {
    DVec3::from_array(*v)
}

fn unit(v: &[f64; 3]) -> DVec3 {
    crate::core::transform::unit_direction(dvec(v))
}

fn finite(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn finite_non_zero(v: &[f64; 3]) -> bool {
    finite(v) && v.iter().any(|x| *x != 0.0)
}

/// Curves and checks the tests of every curve share.
#[cfg(test)]
mod test_support {
    use glam::{DVec3, Vec3};

    use super::*;

    /// A vector in f64, whether it was one or an f32 one.
    pub struct DVecLike(pub DVec3);

    impl From<DVec3> for DVecLike {
        fn from(v: DVec3) -> Self {
            Self(v)
        }
    }

    impl From<Vec3> for DVecLike {
        fn from(v: Vec3) -> Self {
            Self(v.as_dvec3())
        }
    }

    /// `actual` within `tolerance` of `expected`: a translation (f64) or a turned vector (f32).
    pub fn assert_near(actual: impl Into<DVecLike>, expected: DVec3, tolerance: f64) {
        let actual = actual.into().0;
        let error = (actual - expected).length();
        assert!(error <= tolerance, "{actual} is {error:e} from {expected}");
    }

    pub fn orbit(period: f64, phase_degrees: f64) -> Animation {
        Animation::Orbit(Orbit {
            center: [1.0, 2.0, 3.0],
            axis: [0.0, 0.0, 2.0],
            radius: 0.5,
            period,
            phase_degrees,
        })
    }

    pub fn spin_about_y(period: f64) -> Animation {
        Animation::Spin(Spin {
            axis: [0.0, 1.0, 0.0],
            period,
            phase_degrees: 0.0,
            pivot: [0.0; 3],
        })
    }

    pub fn keys(times: &[f64], translations: &[[f64; 3]]) -> Keyframes {
        Keyframes {
            times: times.to_vec(),
            translations: Some(translations.to_vec()),
            rotations: None,
            scales: None,
            interpolation: Interpolation::Linear,
            repeat: Repeat::Loop,
        }
    }

    pub fn translation_at(keys: &Keyframes, time: f64) -> DVec3 {
        apply(
            &[Animation::Keyframes(keys.clone())],
            &Transform::default(),
            time,
        )
        .translation
    }
}

#[cfg(test)]
mod tests {
    use glam::{DVec3, Vec3};

    use super::test_support::*;
    use super::*;

    fn parse(text: &str) -> Result<Animation, ron::error::SpannedError> {
        // The scene parser's options: a scene file reads exactly so.
        ron::Options::default()
            .with_default_extension(
                ron::extensions::Extensions::IMPLICIT_SOME
                    | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
            )
            .from_str(text)
    }

    fn assert_same(a: &Transform, b: &Transform, tolerance: f64) {
        let (a, b) = (a.matrix().to_cols_array(), b.matrix().to_cols_array());
        let error = a
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        assert!(error <= tolerance, "{a:?} and {b:?} differ by {error:e}");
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
    fn every_curve_repeats_after_whole_periods_even_a_million_of_them() {
        let period = 0.7;
        let curves = [
            orbit(period, 0.0),
            spin_about_y(period),
            Animation::Oscillate(Oscillate {
                direction: [1.0, 1.0, 0.0],
                amplitude: 2.0,
                period,
                phase_degrees: 30.0,
            }),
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
        let tilted = Animation::Orbit(Orbit {
            center: [1.0, 2.0, 3.0],
            axis: [1.0, 2.0, 2.0],
            radius: 1.5,
            period,
            phase_degrees: 0.0,
        });
        let orbited = apply(&[tilted], &Transform::default(), time).translation;
        assert!(orbited.is_finite());
        assert_near(orbited, expected, 1e-6 * expected.length());

        let spun = apply(&[spin_about_y(period)], &Transform::default(), time).rotation;
        assert!(spun.is_finite());
        let x = DVec3::new(angle.cos(), 0.0, -angle.sin());
        assert_near(spun * Vec3::X, x, 1e-6);
    }

    #[test]
    fn orbit_then_spin_moves_around_the_circle_and_turns() {
        let animations = [
            Animation::Orbit(Orbit {
                center: [0.0, 1.0, 0.0],
                axis: [0.0, 1.0, 0.0],
                radius: 2.0,
                period: 4.0,
                phase_degrees: 0.0,
            }),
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
                Animation::Orbit(Orbit {
                    center: [0.0, f64::NAN, 0.0],
                    axis: [0.0; 3],
                    radius: f64::INFINITY,
                    period: 0.0,
                    phase_degrees: f64::NAN,
                }),
                vec![
                    "Orbit.center [0.0, NaN, 0.0] is not finite",
                    "Orbit.axis [0.0, 0.0, 0.0] must be finite and non-zero",
                    "Orbit.radius inf is not finite",
                    "Orbit.period 0 must be finite and greater than 0",
                    "Orbit.phase_degrees NaN is not finite",
                ],
            ),
            (
                Animation::Spin(Spin {
                    axis: [0.0, f64::NAN, 1.0],
                    period: f64::INFINITY,
                    phase_degrees: 0.0,
                    pivot: [0.0; 3],
                }),
                vec![
                    "Spin.axis [0.0, NaN, 1.0] must be finite and non-zero",
                    "Spin.period inf must be finite and greater than 0",
                ],
            ),
            (
                Animation::Oscillate(Oscillate {
                    direction: [0.0; 3],
                    amplitude: f64::NAN,
                    period: -1.0,
                    phase_degrees: 0.0,
                }),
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
                            degrees: f64::NAN,
                        },
                    ]),
                    scales: Some(vec![[1.0; 3], [1.0, f64::INFINITY, 1.0], [1.0; 3]]),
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
            Animation::Orbit(Orbit {
                center: [0.0, 1.0, 0.0],
                axis: [0.0, 1.0, 0.0],
                radius: 0.5,
                period: 4.0,
                phase_degrees: 0.0,
            })
        );
        assert_eq!(
            parse("Spin(axis: (0, 0, 1), period: 2, phase_degrees: 45)").unwrap(),
            Animation::Spin(Spin {
                axis: [0.0, 0.0, 1.0],
                period: 2.0,
                phase_degrees: 45.0,
                pivot: [0.0; 3],
            })
        );
        assert_eq!(
            parse("Oscillate(direction: (1, 0, 0), amplitude: 0.1, period: 0.5)").unwrap(),
            Animation::Oscillate(Oscillate {
                direction: [1.0, 0.0, 0.0],
                amplitude: 0.1,
                period: 0.5,
                phase_degrees: 0.0,
            })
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
