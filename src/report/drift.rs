//! The rows of the "drift against run time" report: how far the pose the engine shows after a
//! long run is from the exact one, and how the camera's glide behaves at any frame time.
//!
//! No wgpu, no files. The engine side is what a viewer shows: the World's own clock system fed
//! frames of elapsed time through pauses and speed changes, then its animation system. The
//! exact side is every curve's closed form at the exact scene time, worked in integers where
//! the engine works in floating point. The naive side shows what wrapping by the period saves.

use std::f64::consts::{LN_2, TAU};
use std::time::Duration;

use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3, Quat, Vec2, Vec3};

use super::exact;
use crate::assets::LoadedScene;
use crate::core::animation::{self, Animation};
use crate::core::camera::{CameraController, CameraInput, ControllerSettings, OrbitPose, ViewInfo};
use crate::core::transform::Transform;
use crate::ecs::components::{Animated, FrameInput, Playback};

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

/// What the simulated viewer does on the way to each horizon: the user pauses for 5 s, then
/// runs time at double speed for 10 s, as the viewer's Space and `]`/`[` keys do.
const PLAYBACK_EVENTS: [(u64, PlaybackEvent); 4] = [
    (10, PlaybackEvent::Pause),
    (15, PlaybackEvent::Resume),
    (20, PlaybackEvent::Speed(2.0)),
    (30, PlaybackEvent::Speed(0.5)),
];

#[derive(Clone, Copy)]
enum PlaybackEvent {
    Pause,
    Resume,
    Speed(f64),
}

/// Each frame lands a little after its whole second, as a real frame does.
const FRAME_LATENESS_NANOS: u64 = 7_000_321;

/// The scene time, in nanoseconds, the events above leave at `elapsed` nanoseconds of wall time:
/// worked in integers, apart from the clock.
fn scene_nanos(elapsed: u128) -> u128 {
    const S: u128 = 1_000_000_000;
    match elapsed {
        e if e < 10 * S => e,
        e if e < 15 * S => 10 * S,
        e if e < 20 * S => e - 5 * S,
        e if e < 30 * S => 15 * S + 2 * (e - 20 * S),
        e => e + 5 * S,
    }
}

/// One row per [`HORIZONS`] entry, for every animated entity of `scene`. The engine's side is
/// the real path a viewer takes: the `advance_clock` system fed the frame's elapsed time through
/// the playback anchors the events above leave, then `animate` and the matrices. The exact side
/// is each curve's closed form at the exact scene time, its phase worked in integers
/// ([`exact::cycle_fraction_of_nanos`]). An error that is NaN counts as the worst.
pub fn animation_drift(scene: &LoadedScene) -> Vec<DriftRow> {
    HORIZONS
        .iter()
        .map(|&(horizon, seconds)| {
            let elapsed_nanos =
                u128::from(seconds as u64) * 1_000_000_000 + u128::from(FRAME_LATENESS_NANOS);
            let scene_time = scene_nanos(elapsed_nanos);
            let mut world = viewer_world(scene, elapsed_nanos);
            let mut row = DriftRow {
                horizon,
                seconds,
                worst_position_error: 0.0,
                worst_rotation_error_radians: 0.0,
                naive_f32_position_error: 0.0,
            };
            let mut animated = world.query::<(&Animated, &Transform)>();
            for (animated, shown) in animated.iter(&world) {
                let (position, rotation) = closed_form(animated, scene_time);
                let scale = motion_scale(&animated.animations);
                row.worst_position_error = worse(
                    row.worst_position_error,
                    relative_error(shown.translation, position, scale),
                );
                row.worst_rotation_error_radians = worse(
                    row.worst_rotation_error_radians,
                    exact::angle_between(shown.rotation, rotation),
                );
                let naive = naive_f32_translation(animated, scene_time as f64 * 1e-9);
                row.naive_f32_position_error = worse(
                    row.naive_f32_position_error,
                    relative_error(naive, position, scale),
                );
            }
            row
        })
        .collect()
}

/// The scene's World after a viewer's frames: one at start, one at each playback event before
/// `elapsed_nanos`, and the last at it.
fn viewer_world(scene: &LoadedScene, elapsed_nanos: u128) -> World {
    let mut world = crate::ecs::scene_world(scene);
    world.insert_resource(Playback::default());
    world.insert_resource(FrameInput::default());
    let mut schedule = crate::ecs::frame_schedule();
    crate::ecs::add_interactive_systems(&mut schedule);
    let mut frame = |world: &mut World, elapsed: Duration| {
        world.resource_mut::<FrameInput>().elapsed = elapsed;
        schedule.run(world);
    };
    frame(&mut world, Duration::ZERO);
    for (at, event) in PLAYBACK_EVENTS {
        let at_nanos = u128::from(at) * 1_000_000_000 + u128::from(FRAME_LATENESS_NANOS);
        if at_nanos > elapsed_nanos {
            break;
        }
        let now = Duration::from_nanos(at_nanos as u64);
        let mut playback = world.resource_mut::<Playback>();
        match event {
            PlaybackEvent::Pause => playback.pause(now),
            PlaybackEvent::Resume => playback.resume(now),
            PlaybackEvent::Speed(factor) => playback.scale_speed(now, factor),
        }
        frame(&mut world, now);
    }
    frame(&mut world, Duration::from_nanos(elapsed_nanos as u64));
    world
}

/// The pose at exactly `scene_nanos`: each cyclic curve's angle from the integer fraction of
/// its period. Keyframes, which have no period, are posed by the engine's own interpolation at
/// the exact time, so for them only the clock is measured.
fn closed_form(animated: &Animated, scene_nanos: u128) -> (DVec3, DQuat) {
    let angle = |period: f64, phase_degrees: f64| {
        let fraction = exact::cycle_fraction_of_nanos(scene_nanos, period).unwrap_or(f64::NAN);
        TAU * fraction + phase_degrees.to_radians()
    };
    let base = &animated.base;
    let (mut translation, mut rotation) = (base.translation, base.rotation.as_dquat());
    let scale = base.scale.as_dvec3();
    for animation in &animated.animations {
        match animation {
            Animation::Orbit(orbit) => {
                let axis = DVec3::from(orbit.axis).normalize();
                let start = axis.any_orthonormal_vector() * orbit.radius;
                let turn = DQuat::from_axis_angle(axis, angle(orbit.period, orbit.phase_degrees));
                translation = DVec3::from(orbit.center) + turn * start;
            }
            Animation::Spin(spin) => {
                let axis = DVec3::from(spin.axis).normalize();
                let turn = DQuat::from_axis_angle(axis, angle(spin.period, spin.phase_degrees));
                let pivot = translation + rotation * (scale * DVec3::from(spin.pivot));
                translation = pivot + turn * (translation - pivot);
                rotation = turn * rotation;
            }
            Animation::Oscillate(oscillate) => {
                let along = DVec3::from(oscillate.direction).normalize();
                let swing = angle(oscillate.period, oscillate.phase_degrees).sin();
                translation += along * oscillate.amplitude * swing;
            }
            Animation::Keyframes(_) => {
                let at = Transform {
                    translation,
                    rotation: rotation.as_quat(),
                    scale: base.scale,
                };
                let pose = animation::apply_exact(
                    std::slice::from_ref(animation),
                    &at,
                    scene_nanos as f64 * 1e-9,
                );
                translation = pose.translation;
                rotation = pose.rotation;
            }
        }
    }
    (translation, rotation)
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
    use std::path::{Path, PathBuf};

    use super::*;
    use crate::assets::{AssetCache, Limits};

    const QUAD: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n";

    /// A scene of one quad per animation, each with its own transform.
    fn scene_of(objects: &[(&str, &str)]) -> LoadedScene {
        let objects: Vec<String> = objects
            .iter()
            .map(|(transform, animation)| {
                format!("(obj: \"q.obj\", transform: ({transform}), animations: [{animation}])")
            })
            .collect();
        let scene = format!(
            "Scene(camera: (eye: (0, 0, 5), target: (0, 0, 0)), objects: [{}])",
            objects.join(", ")
        );
        let files = [
            (PathBuf::from("d/scene.ron"), scene.into_bytes()),
            (PathBuf::from("d/q.obj"), QUAD.as_bytes().to_vec()),
        ];
        let mut cache = AssetCache::in_memory(Limits::default(), files);
        crate::assets::load_scene_cached(Path::new("d/scene.ron"), &mut cache).unwrap()
    }

    /// An orbit, a spin and an oscillation for each of three periods: one no binary fraction,
    /// one that divides every horizon but the first, one a little over a day.
    fn cyclic() -> LoadedScene {
        let objects: Vec<(String, String)> = [0.7, 3.0, 86400.3]
            .into_iter()
            .flat_map(|period| {
                [
                    (
                        String::new(),
                        format!("Orbit(center: (0, 1, 0), axis: (0, 1, 0), radius: 0.5, period: {period})"),
                    ),
                    (
                        "rotate: (axis: (1, 0, 0), degrees: 17)".to_string(),
                        format!("Spin(axis: (1, 2, 2), period: {period})"),
                    ),
                    (
                        "translate: (1, 2, 3)".to_string(),
                        format!("Oscillate(direction: (0, 0, 2), amplitude: 0.25, period: {period}, phase_degrees: 30)"),
                    ),
                ]
            })
            .collect();
        let borrowed: Vec<(&str, &str)> = objects
            .iter()
            .map(|(t, a)| (t.as_str(), a.as_str()))
            .collect();
        scene_of(&borrowed)
    }

    /// Bounds set from what the f64 clock achieves with frames that land between whole
    /// milliseconds (`FRAME_LATENESS_NANOS`): 2e-16 of the motion after a second, 5.4e-9 after
    /// a year, the turn within 7.4e-8 rad (a quaternion of f32s holds no better). A clock kept in
    /// f32 is 2.5e-8 off after one second, 1.4e-5 after a minute.
    const POSITION_BOUND: f64 = 1e-8;
    const ROTATION_BOUND_RADIANS: f64 = 2e-7;

    #[test]
    fn the_viewers_clock_keeps_every_curve_within_what_f64_allows_for_a_year() {
        let rows = animation_drift(&cyclic());
        assert_eq!(rows.len(), HORIZONS.len());
        for row in &rows {
            assert!(row.worst_position_error < POSITION_BOUND, "{row:?}");
            assert!(
                row.worst_rotation_error_radians < ROTATION_BOUND_RADIANS,
                "{row:?}"
            );
        }
        assert_eq!(rows.last().unwrap().seconds, 31_536_000.0);
    }

    #[test]
    fn the_naive_f32_way_is_far_off_after_a_year() {
        let rows = animation_drift(&cyclic());
        let year = rows.last().unwrap();
        assert!(year.naive_f32_position_error > 1e-4, "{year:?}");
        assert!(year.naive_f32_position_error > 100.0 * year.worst_position_error);
    }

    #[test]
    fn keyframes_drift_only_by_the_clock_and_the_rounding_to_f32() {
        let keys = "Keyframes(times: [0, 0.3, 1.1], translations: [(0, 0, 0), (1, 2, 3), (-1, 0.5, 2)], interpolation: Smooth)";
        for row in animation_drift(&scene_of(&[("", keys)])) {
            assert!(row.worst_position_error < 1e-7, "{row:?}");
            assert!(row.worst_rotation_error_radians < 1e-7, "{row:?}");
        }
    }

    #[test]
    fn the_simulated_viewer_pauses_and_runs_fast_as_its_events_say() {
        const S: u128 = 1_000_000_000;
        assert_eq!(scene_nanos(12 * S), 10 * S, "paused from 10 s to 15 s");
        assert_eq!(
            scene_nanos(25 * S),
            25 * S,
            "15 s of scene time at 20 s, then double speed"
        );
        assert_eq!(scene_nanos(60 * S), 65 * S);
    }

    #[test]
    fn smoothing_follows_its_closed_form_at_every_frame_time_and_never_overshoots() {
        let rows = camera_smoothing_stability();
        assert_eq!(rows.len(), SMOOTHING_FRAME_TIMES.len());
        for row in &rows {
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
