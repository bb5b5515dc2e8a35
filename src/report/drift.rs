//! The rows of the "drift against run time" report: how far the pose the engine shows after a
//! long run is from the exact one, and how the camera's glide behaves at any frame time.
//!
//! Pure functions of the animations and the camera controller: no wgpu, no files. The engine
//! side goes through the viewer's own clock ([`Playback`]) and [`animation::apply`], so the
//! report measures what a viewer shows; the exact side is the same closed form kept in f64 at
//! the exact time ([`animation::apply_exact`]). The naive side shows what wrapping saves.

use std::f64::consts::LN_2;
use std::time::Duration;

use glam::{DVec3, Quat, Vec2, Vec3};

use super::exact;
use crate::core::animation::{self, Animation};
use crate::core::camera::{CameraController, CameraInput, ControllerSettings, OrbitPose, ViewInfo};
use crate::core::transform::Transform;
use crate::ecs::components::{Animated, Playback};

/// The run times the report looks at, from a second to a year.
pub const HORIZONS: [(&str, f64); 6] = [
    ("1 s", 1.0),
    ("1 min", 60.0),
    ("1 h", 3600.0),
    ("1 day", 86400.0),
    ("30 days", 2_592_000.0),
    ("1 year", 31_536_000.0),
];

/// The frame times the camera's glide is driven with, from a stalled clock to a frozen laptop.
pub const SMOOTHING_FRAME_TIMES: [f64; 7] = [0.0, 1e-4, 1.0 / 240.0, 1.0 / 60.0, 0.1, 1.0, 10.0];

/// The worst drift over every animated entity after one run time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftRow {
    pub horizon: &'static str,
    pub seconds: f64,
    /// |p_engine − p_exact| / max(|p_exact|, scale), where scale is the entity's largest orbit
    /// radius, oscillation amplitude or spin pivot distance, and at least 1e-6.
    pub worst_position_error: f64,
    /// The angle of the rotation from the exact orientation to the engine's.
    pub worst_rotation_error_radians: f64,
    /// The position error, relative as above, of orbits and oscillations worked the naive way:
    /// time in f32 and the angle 2π·t/period in f32, with no wrap by the period.
    pub naive_f32_position_error: f64,
}

/// One row per [`HORIZONS`] entry; an error that is NaN counts as the worst.
pub fn animation_drift(entities: &[(String, Animated)]) -> Vec<DriftRow> {
    HORIZONS
        .iter()
        .map(|&(horizon, seconds)| {
            let shown_seconds = Playback::default().scene_seconds(Duration::from_secs_f64(seconds));
            let mut row = DriftRow {
                horizon,
                seconds,
                worst_position_error: 0.0,
                worst_rotation_error_radians: 0.0,
                naive_f32_position_error: 0.0,
            };
            for (_, animated) in entities {
                let shown = animation::apply(&animated.animations, &animated.base, shown_seconds);
                let exact = animation::apply_exact(&animated.animations, &animated.base, seconds);
                let scale = motion_scale(&animated.animations);
                row.worst_position_error = worse(
                    row.worst_position_error,
                    relative_error(shown.translation, exact.translation, scale),
                );
                row.worst_rotation_error_radians = worse(
                    row.worst_rotation_error_radians,
                    exact::angle_between(shown.rotation, exact.rotation),
                );
                row.naive_f32_position_error = worse(
                    row.naive_f32_position_error,
                    relative_error(
                        naive_f32_translation(animated, seconds),
                        exact.translation,
                        scale,
                    ),
                );
            }
            row
        })
        .collect()
}

/// The camera's glide over about one second of frames of one length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmoothingRow {
    pub dt: f64,
    pub steps: usize,
    /// The share of the way to the goal still to go after the last frame: of yaw, pitch and
    /// log distance, the one farthest from `closed_form`.
    pub remaining_after_one_second: f64,
    /// exp(−ln 2 · T / half-life), with T = steps · dt the time simulated.
    pub closed_form: f64,
    /// The farthest any of them went past the goal in any frame, as a share of its way.
    pub overshoot: f64,
    /// Every pose and eye of every frame was finite.
    pub finite: bool,
}

/// One row per [`SMOOTHING_FRAME_TIMES`] entry. Frames shorter than a second are repeated to
/// cover one second; a frame of 0 or of a second or more is run once.
pub fn camera_smoothing_stability() -> Vec<SmoothingRow> {
    SMOOTHING_FRAME_TIMES
        .iter()
        .map(|&dt| smoothing_row(dt))
        .collect()
}

fn smoothing_row(dt: f64) -> SmoothingRow {
    let steps = if dt > 0.0 && dt < 1.0 {
        (1.0 / dt).round() as usize
    } else {
        1
    };
    let half_life = ControllerSettings::default().smoothing_half_life_seconds;
    let closed_form = (-LN_2 * steps as f64 * dt / half_life).exp();
    let (mut camera, start, goal) = camera_sent_to_goal();
    let mut remaining = [1.0; 3];
    let mut overshoot = 0.0;
    let mut finite = true;
    for _ in 0..steps {
        camera.update(&CameraInput::default(), dt, &SMOOTHING_VIEW);
        let pose = camera.pose();
        finite &= pose.target.is_finite()
            && [pose.yaw, pose.pitch, pose.distance]
                .iter()
                .all(|v| v.is_finite())
            && camera.eye().is_finite();
        remaining = remaining_shares(&start, &goal, &pose);
        overshoot = remaining
            .iter()
            .fold(overshoot, |worst, &share| worse(worst, -share));
    }
    let remaining_after_one_second = remaining
        .into_iter()
        .max_by(|a, b| (a - closed_form).abs().total_cmp(&(b - closed_form).abs()))
        .unwrap_or(f64::NAN);
    SmoothingRow {
        dt,
        steps,
        remaining_after_one_second,
        closed_form,
        overshoot,
        finite,
    }
}

/// A camera with default smoothing just sent to a new goal (turned, tilted and zoomed out) and
/// not yet moved, with where it starts and where it is going.
fn camera_sent_to_goal() -> (CameraController, OrbitPose, OrbitPose) {
    let new_camera = || CameraController::new(DVec3::new(1.0, 2.0, 5.0), DVec3::ONE, Vec3::Y);
    let input = CameraInput {
        orbit_drag: Vec2::new(200.0, 40.0),
        zoom_steps: -3.0,
        ..CameraInput::default()
    };
    let mut camera = new_camera();
    let start = camera.pose();
    camera.update(&input, 0.0, &SMOOTHING_VIEW);
    // The goal is private to the controller: a twin given the same input and an endless frame
    // lands exactly on it.
    let mut twin = new_camera();
    twin.update(&input, f64::INFINITY, &SMOOTHING_VIEW);
    (camera, start, twin.pose())
}

const SMOOTHING_VIEW: ViewInfo = ViewInfo {
    fov_y_degrees: 45.0,
    aspect: 4.0 / 3.0,
    viewport_height_px: 600.0,
    scene_bounds: None,
};

/// The share of the way from `start` to `goal` that `pose` has still to go in yaw, pitch and
/// log distance (the controller eases distance in log space); negative past the goal.
fn remaining_shares(start: &OrbitPose, goal: &OrbitPose, pose: &OrbitPose) -> [f64; 3] {
    [
        (goal.yaw - pose.yaw) / (goal.yaw - start.yaw),
        (goal.pitch - pose.pitch) / (goal.pitch - start.pitch),
        (goal.distance / pose.distance).ln() / (goal.distance / start.distance).ln(),
    ]
}

/// The translation as a program keeping time in f32 would work it.
fn naive_f32_translation(animated: &Animated, time: f64) -> DVec3 {
    let time = time as f32;
    let naive_angle = |period: f64, phase_degrees: f64| {
        std::f32::consts::TAU * time / period as f32 + (phase_degrees as f32).to_radians()
    };
    let mut translation = animated.base.translation.as_vec3();
    let mut rotation = animated.base.rotation;
    let scale = animated.base.scale;
    for animation in &animated.animations {
        match animation {
            Animation::Orbit(orbit) => {
                let axis = v32(&orbit.axis).normalize();
                let start = axis.any_orthonormal_vector();
                let angle = naive_angle(orbit.period, orbit.phase_degrees);
                let turned = start * angle.cos() + axis.cross(start) * angle.sin();
                translation = v32(&orbit.center) + turned * orbit.radius as f32;
            }
            Animation::Oscillate(oscillate) => {
                let angle = naive_angle(oscillate.period, oscillate.phase_degrees);
                translation += v32(&oscillate.direction).normalize()
                    * oscillate.amplitude as f32
                    * angle.sin();
            }
            Animation::Spin(spin) => {
                let turn = Quat::from_axis_angle(
                    v32(&spin.axis).normalize(),
                    naive_angle(spin.period, spin.phase_degrees),
                );
                let pivot = translation + rotation * (scale * v32(&spin.pivot));
                translation = pivot + turn * (translation - pivot);
                rotation = turn * rotation;
            }
            Animation::Keyframes(_) => {
                let keyed = animation::apply(
                    std::slice::from_ref(animation),
                    &Transform {
                        translation: translation.as_dvec3(),
                        rotation,
                        scale,
                    },
                    f64::from(time),
                );
                translation = keyed.translation.as_vec3();
                rotation = keyed.rotation;
            }
        }
    }
    translation.as_dvec3()
}

/// How far the animations move an entity: position errors are relative to the larger of this
/// and the distance from the origin, so an orbit about the origin is not judged by its centre.
fn motion_scale(animations: &[Animation]) -> f64 {
    animations
        .iter()
        .map(|animation| match animation {
            Animation::Orbit(orbit) => orbit.reach(),
            Animation::Oscillate(oscillate) => oscillate.reach(),
            // A pivot away from the origin swings the translation on a circle that wide.
            Animation::Spin(spin) => spin.reach(),
            Animation::Keyframes(_) => 0.0,
        })
        .fold(1e-6, f64::max)
}

fn relative_error(shown: DVec3, exact: DVec3, scale: f64) -> f64 {
    (shown - exact).length() / exact.length().max(scale)
}

/// A position or direction as a program keeping them in f32 would hold it.
fn v32(v: &[f64; 3]) -> Vec3 {
    DVec3::from(*v).as_vec3()
}

/// The larger error, with NaN the largest of all: a report must not hide a broken pose.
fn worse(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::animation::{Orbit, Oscillate, Spin};

    fn animated(base: Transform, animation: Animation) -> Animated {
        Animated {
            base,
            animations: vec![animation],
        }
    }

    /// An orbit, a spin and an oscillation for each of three periods: one no binary fraction,
    /// one that divides every horizon but the first, one a little over a day.
    fn entities() -> Vec<(String, Animated)> {
        [0.7, 3.0, 86400.3]
            .into_iter()
            .flat_map(|period| {
                [
                    (
                        format!("orbit {period}"),
                        animated(
                            Transform::default(),
                            Animation::Orbit(Orbit {
                                center: [0.0, 1.0, 0.0],
                                axis: [0.0, 1.0, 0.0],
                                radius: 0.5,
                                period,
                                phase_degrees: 0.0,
                            }),
                        ),
                    ),
                    (
                        format!("spin {period}"),
                        animated(
                            Transform {
                                rotation: Quat::from_rotation_x(0.3),
                                ..Transform::default()
                            },
                            Animation::Spin(Spin {
                                axis: [1.0, 2.0, 2.0],
                                period,
                                phase_degrees: 0.0,
                                pivot: [0.0; 3],
                            }),
                        ),
                    ),
                    (
                        format!("oscillate {period}"),
                        animated(
                            Transform::from_translation(DVec3::new(1.0, 2.0, 3.0)),
                            Animation::Oscillate(Oscillate {
                                direction: [0.0, 0.0, 2.0],
                                amplitude: 0.25,
                                period,
                                phase_degrees: 30.0,
                            }),
                        ),
                    ),
                ]
            })
            .collect()
    }

    #[test]
    fn orbit_spin_and_oscillation_drift_less_than_a_millionth_even_after_a_year() {
        let rows = animation_drift(&entities());
        assert_eq!(rows.len(), HORIZONS.len());
        for row in &rows {
            println!("{row:?}");
            assert!(row.worst_position_error < 1e-6, "{row:?}");
            assert!(row.worst_rotation_error_radians < 1e-6, "{row:?}");
        }
        assert_eq!(rows.last().unwrap().seconds, 31_536_000.0);
    }

    #[test]
    fn the_naive_f32_way_is_far_off_after_a_year() {
        let rows = animation_drift(&entities());
        let year = rows.last().unwrap();
        assert!(year.naive_f32_position_error > 1e-4, "{year:?}");
        assert!(year.naive_f32_position_error > 100.0 * year.worst_position_error);
    }

    #[test]
    fn keyframes_drift_only_by_the_final_rounding_to_f32() {
        let keys = Animation::Keyframes(animation::Keyframes {
            times: vec![0.0, 0.3, 1.1],
            translations: Some(vec![[0.0; 3], [1.0, 2.0, 3.0], [-1.0, 0.5, 2.0]]),
            rotations: None,
            scales: None,
            interpolation: animation::Interpolation::Smooth,
            repeat: animation::Repeat::Loop,
        });
        let entities = [("keys".to_string(), animated(Transform::default(), keys))];
        for row in animation_drift(&entities) {
            assert!(row.worst_position_error < 1e-7, "{row:?}");
            assert!(row.worst_rotation_error_radians < 1e-7, "{row:?}");
        }
    }

    #[test]
    fn smoothing_follows_its_closed_form_at_every_frame_time_and_never_overshoots() {
        let rows = camera_smoothing_stability();
        assert_eq!(rows.len(), SMOOTHING_FRAME_TIMES.len());
        for row in &rows {
            println!("{row:?}");
            assert!(
                (row.remaining_after_one_second - row.closed_form).abs() < 1e-9,
                "{row:?}"
            );
            assert_eq!(row.overshoot, 0.0, "{row:?}");
            assert!(row.finite, "{row:?}");
        }
        let stalled = &rows[0];
        assert_eq!(
            (stalled.steps, stalled.remaining_after_one_second),
            (1, 1.0)
        );
        assert_eq!(rows[1].steps, 10_000);
        assert_eq!(rows[2].steps, 240);
    }
}
