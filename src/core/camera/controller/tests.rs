//! The controller against the motion it promises: smoothing half-lives, orbit limits, framing.

use std::f64::consts::PI;

use super::*;

const HALF_LIFE: f64 = 0.08;

fn view() -> ViewInfo {
    ViewInfo {
        fov_y_degrees: 60.0,
        aspect: 1.5,
        viewport_height_px: 600.0,
        scene_bounds: None,
    }
}

fn snapping() -> ControllerSettings {
    ControllerSettings {
        smoothing_half_life_seconds: 0.0,
        ..ControllerSettings::default()
    }
}

/// Looking down -Z at the origin from 5 units away, +Y up, no smoothing.
fn snapping_controller() -> CameraController {
    CameraController::with_settings(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, Vec3::Y, snapping())
}

fn assert_near(actual: DVec3, expected: DVec3, tolerance: f64) {
    assert!(
        actual.distance(expected) <= tolerance,
        "{actual} is not within {tolerance} of {expected}"
    );
}

fn orbit(x: f32, y: f32) -> CameraInput {
    CameraInput {
        orbit_drag: Vec2::new(x, y),
        ..CameraInput::default()
    }
}

/// What a look-at matrix needs: finite, distinct points, a view not parallel to up.
fn assert_drawable(controller: &CameraController) {
    let (eye, target, up) = (controller.eye(), controller.target(), controller.up());
    assert!(eye.is_finite() && target.is_finite(), "{eye} {target}");
    assert_ne!(eye, target);
    let forward = (target - eye).normalize();
    assert!(
        forward.dot(up.as_dvec3()).abs() < 0.99999,
        "{forward} is parallel to {up}"
    );
    assert!(glam::dcamera::rh::view::look_at_mat4(eye, target, up.as_dvec3()).is_finite());
}

#[test]
fn a_placed_camera_shows_that_view_at_once_and_keeps_its_mode() {
    let mut controller = snapping_controller();
    controller.update(
        &CameraInput {
            toggle_fly: true,
            ..CameraInput::default()
        },
        0.0,
        &view(),
    );
    let (eye, target) = (DVec3::new(3.0, 2.0, -4.0), DVec3::new(0.5, 0.25, 1.0));
    controller.place(eye, target);
    assert_near(controller.eye(), eye, 1e-12);
    assert_near(controller.target(), target, 1e-12);
    assert!(controller.is_settled());
    assert_eq!(controller.mode(), CameraMode::Fly);
    controller.place(eye, eye);
    assert_near(controller.eye(), eye, 1e-12);
}

#[test]
fn orbit_drag_turns_by_the_expected_angles_about_a_fixed_target() {
    let mut camera = snapping_controller();
    camera.update(&orbit(100.0, 50.0), 1.0 / 60.0, &view());
    let pose = camera.pose();
    assert!((pose.yaw - -0.5).abs() < 1e-12, "{}", pose.yaw);
    assert!((pose.pitch - -0.25).abs() < 1e-12, "{}", pose.pitch);
    assert_eq!(pose.distance, 5.0);
    assert_eq!(pose.target, DVec3::ZERO);
    // Dragging right and down swings the camera left and up round the target, so the
    // scene turns with the mouse and is seen from above.
    let (yaw, pitch) = (0.5f64, 0.25f64);
    let expected = DVec3::new(
        -yaw.sin() * pitch.cos(),
        pitch.sin(),
        yaw.cos() * pitch.cos(),
    ) * 5.0;
    assert_near(camera.eye(), expected, 1e-6);
    assert_eq!(camera.target(), DVec3::ZERO);
}

#[test]
fn pitch_stops_at_the_limit_and_the_eye_never_crosses_the_pole() {
    let limit = snapping().pitch_limit_radians;
    let mut camera = snapping_controller();
    for _ in 0..20 {
        camera.update(&orbit(0.0, 100.0), 1.0 / 60.0, &view());
        assert!(camera.pose().pitch >= -limit);
        // Still on the side it started on, +Z, however far the drag went.
        assert!(camera.eye().z > 0.0, "{}", camera.eye());
    }
    assert_eq!(camera.pose().pitch, -limit);
    camera.update(&orbit(0.0, -1e9), 1.0 / 60.0, &view());
    assert_eq!(camera.pose().pitch, limit);
    let forward = (camera.target() - camera.eye()).normalize();
    assert!((forward.dot(DVec3::Y) - limit.sin()).abs() < 1e-6);
    assert!(camera.eye().z > 0.0 && camera.eye().y < 0.0);
    assert_drawable(&camera);
}

#[test]
fn a_pan_across_the_viewport_moves_the_target_by_the_visible_height() {
    let mut camera = snapping_controller();
    let visible_height = 2.0 * 5.0 * 30f64.to_radians().tan();
    let pan = |x, y| CameraInput {
        pan_drag: Vec2::new(x, y),
        ..CameraInput::default()
    };
    // Dragging down pulls the scene down, so the camera rises.
    camera.update(&pan(0.0, 600.0), 1.0 / 60.0, &view());
    assert_near(camera.pose().target, DVec3::Y * visible_height, 1e-12);
    assert_near(camera.eye(), DVec3::new(0.0, visible_height, 5.0), 1e-6);
    assert_eq!(camera.pose().distance, 5.0);
    // Dragging right by half the height pulls the scene right, so the camera goes left.
    camera.update(&pan(300.0, 0.0), 1.0 / 60.0, &view());
    assert_near(
        camera.pose().target,
        DVec3::new(-visible_height / 2.0, visible_height, 0.0),
        1e-12,
    );
}

#[test]
fn zoom_is_exponential_in_distance_and_clamps_at_both_ends() {
    let settings = snapping();
    let mut camera = snapping_controller();
    let zoom = |steps| CameraInput {
        zoom_steps: steps,
        ..CameraInput::default()
    };
    camera.update(&zoom(3.0), 1.0 / 60.0, &view());
    assert!((camera.pose().distance - 5.0 * 0.9f64.powi(3)).abs() < 1e-12);
    camera.update(&zoom(-5.0), 1.0 / 60.0, &view());
    assert!((camera.pose().distance - 5.0 / 0.9f64.powi(2)).abs() < 1e-12);
    camera.update(&zoom(1e6), 1.0 / 60.0, &view());
    assert_eq!(camera.pose().distance, settings.min_distance);
    assert_drawable(&camera);
    camera.update(&zoom(-1e6), 1.0 / 60.0, &view());
    assert_eq!(camera.pose().distance, settings.max_distance);
    assert_drawable(&camera);
    assert_eq!(camera.pose().target, DVec3::ZERO);
}

#[test]
fn frame_all_centres_the_bounds_and_fits_their_sphere_in_the_narrower_fov() {
    let frame = CameraInput {
        frame_all: true,
        ..CameraInput::default()
    };
    let unit_box = Some((DVec3::ZERO, DVec3::ONE));
    let radius = 3f64.sqrt() / 2.0;
    for (aspect, narrow_half_fov) in [
        (1.5, 30f64.to_radians()),
        (0.5, (30f64.to_radians().tan() * 0.5).atan()),
    ] {
        let mut camera = snapping_controller();
        camera.update(&orbit(40.0, 30.0), 1.0 / 60.0, &view());
        let turned = camera.pose();
        let view = ViewInfo {
            aspect,
            scene_bounds: unit_box,
            ..view()
        };
        camera.update(&frame, 1.0 / 60.0, &view);
        let pose = camera.pose();
        assert_eq!(pose.target, DVec3::splat(0.5));
        assert_eq!((pose.yaw, pose.pitch), (turned.yaw, turned.pitch));
        // The sphere's tangent from the eye runs exactly along the edge of the view.
        let tangent_angle = (radius / pose.distance).asin();
        assert!(
            (tangent_angle - narrow_half_fov).abs() < 1e-12,
            "aspect {aspect}"
        );
    }

    let mut camera = snapping_controller();
    camera.update(&frame, 1.0 / 60.0, &view());
    assert_eq!(camera.pose(), camera.home, "no bounds, no change");
    let point = ViewInfo {
        scene_bounds: Some((DVec3::ONE, DVec3::ONE)),
        ..view()
    };
    camera.update(&frame, 1.0 / 60.0, &point);
    assert_eq!(camera.pose().target, DVec3::ONE);
    assert_eq!(camera.pose().distance, snapping().min_distance);
    assert_drawable(&camera);
}

#[test]
fn reset_returns_home_in_orbit_mode() {
    let mut camera = snapping_controller();
    let (eye, target) = (camera.eye(), camera.target());
    let everything = CameraInput {
        orbit_drag: Vec2::new(120.0, -40.0),
        pan_drag: Vec2::new(30.0, 70.0),
        zoom_steps: 4.0,
        toggle_fly: true,
        ..CameraInput::default()
    };
    camera.update(&everything, 1.0 / 60.0, &view());
    assert_eq!(camera.mode(), CameraMode::Fly);
    assert_ne!(camera.eye(), eye);
    let reset = CameraInput {
        reset: true,
        ..CameraInput::default()
    };
    camera.update(&reset, 1.0 / 60.0, &view());
    assert_eq!(camera.mode(), CameraMode::Orbit);
    assert_eq!(camera.pose(), camera.home);
    assert_eq!((camera.eye(), camera.target()), (eye, target));
}

/// A controller with default smoothing whose goal has just been turned 1 radian, panned
/// and zoomed, with the shown camera not yet moved.
fn smoothing_controller(mode: CameraMode) -> CameraController {
    let mut camera = CameraController::new(DVec3::new(1.0, 2.0, 5.0), DVec3::ONE, Vec3::Y);
    let input = CameraInput {
        orbit_drag: Vec2::new(200.0, 40.0),
        pan_drag: Vec2::new(-50.0, 80.0),
        zoom_steps: -3.0,
        toggle_fly: mode == CameraMode::Fly,
        ..CameraInput::default()
    };
    let start = camera.pose();
    camera.update(&input, 0.0, &view());
    assert_eq!(
        camera.pose(),
        start,
        "dt = 0 leaves the shown camera where it was"
    );
    assert!(!camera.is_settled());
    camera
}

#[test]
fn smoothing_covers_the_closed_form_fraction_of_the_way_each_frame() {
    let mut camera = smoothing_controller(CameraMode::Orbit);
    let (start, goal) = (camera.current, camera.goal);
    camera.update(&CameraInput::default(), 1.0 / 60.0, &view());
    let covered = 1.0 - (-LN_2 / 60.0 / HALF_LIFE).exp();
    let pose = camera.pose();
    assert!((pose.yaw - (start.yaw + (goal.yaw - start.yaw) * covered)).abs() < 1e-12);
    assert!((pose.pitch - (start.pitch + (goal.pitch - start.pitch) * covered)).abs() < 1e-12);
    assert_near(pose.target, start.target.lerp(goal.target, covered), 1e-12);
    let log_distance = start.distance.ln() + (goal.distance / start.distance).ln() * covered;
    assert!((pose.distance.ln() - log_distance).abs() < 1e-12);
    assert!(!camera.is_settled());

    for long_frame in [10.0, 1e9, f64::INFINITY] {
        let mut camera = smoothing_controller(CameraMode::Orbit);
        camera.update(&CameraInput::default(), long_frame, &view());
        assert_eq!(camera.pose(), camera.goal, "dt {long_frame}");
        assert!(camera.is_settled());
    }
}

#[test]
fn smoothing_settles_at_a_high_frame_rate_far_from_the_origin() {
    let far = DVec3::new(1000.0, 0.0, 0.0);
    let mut camera = CameraController::new(far + DVec3::Z, far, Vec3::Y);
    camera.update(&orbit(300.0, 100.0), 0.0, &view());
    let frames = (1..=240 * 3)
        .find(|_| {
            camera.update(&CameraInput::default(), 1.0 / 240.0, &view());
            camera.is_settled()
        })
        .expect("settled within 3 s");
    // log2(1.5 rad / 1e-5) half-lives of 0.08 s is about 1.4 s.
    assert!((300..=360).contains(&frames), "{frames} frames");
    assert_eq!(camera.pose(), camera.goal);
}

#[test]
fn two_half_frames_land_where_one_whole_frame_does() {
    for mode in [CameraMode::Orbit, CameraMode::Fly] {
        let mut whole = smoothing_controller(mode);
        let mut halves = smoothing_controller(mode);
        whole.update(&CameraInput::default(), 1.0 / 30.0, &view());
        halves.update(&CameraInput::default(), 1.0 / 60.0, &view());
        halves.update(&CameraInput::default(), 1.0 / 60.0, &view());
        let (a, b) = (whole.pose(), halves.pose());
        assert!((a.yaw - b.yaw).abs() < 1e-9, "{mode:?}");
        assert!((a.pitch - b.pitch).abs() < 1e-9, "{mode:?}");
        assert!((a.distance - b.distance).abs() < 1e-9, "{mode:?}");
        assert_near(a.target, b.target, 1e-9);
        assert_near(whole.eye(), halves.eye(), 1e-5);
    }
}

#[test]
fn fly_moves_the_eye_along_the_view_and_turns_about_it() {
    let settings = ControllerSettings {
        fly_radii_per_second: 2.0,
        ..snapping()
    };
    let mut camera =
        CameraController::with_settings(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, Vec3::Y, settings);
    let toggle = CameraInput {
        toggle_fly: true,
        ..CameraInput::default()
    };
    camera.update(&toggle, 1.0 / 60.0, &view());
    assert_eq!(camera.mode(), CameraMode::Fly);

    let forward = CameraInput {
        fly_move: Vec3::Z,
        ..CameraInput::default()
    };
    let bounds = ViewInfo {
        scene_bounds: Some((DVec3::splat(-1.0), DVec3::splat(1.0))),
        ..view()
    };
    camera.update(&forward, 0.1, &bounds);
    let travelled = 2.0 * 3f64.sqrt() * 0.1;
    assert_near(camera.eye(), DVec3::new(0.0, 0.0, 5.0 - travelled), 1e-6);
    assert_near(
        camera.pose().target,
        DVec3::new(0.0, 0.0, -travelled),
        1e-12,
    );

    // Turning right a quarter turn: the eye stays, the target swings to its right.
    let eye = camera.eye();
    let quarter_turn = (FRAC_PI_2 / settings.orbit_radians_per_pixel) as f32;
    camera.update(&orbit(quarter_turn, 0.0), 1.0 / 60.0, &bounds);
    assert_near(camera.eye(), eye, 1e-6);
    assert_near(camera.target(), eye + DVec3::X * 5.0, 1e-5);

    let (eye, target) = (camera.eye(), camera.target());
    camera.update(&toggle, 1.0 / 60.0, &bounds);
    assert_eq!(camera.mode(), CameraMode::Orbit);
    assert_eq!((camera.eye(), camera.target()), (eye, target));
    camera.update(&forward, 0.1, &bounds);
    assert_eq!(camera.eye(), eye, "movement keys do nothing in orbit");
}

#[test]
fn a_z_up_scene_orbits_about_z() {
    let mut camera = CameraController::with_settings(
        DVec3::new(0.0, -5.0, 1.0),
        DVec3::new(0.0, 0.0, 1.0),
        Vec3::new(0.0, 0.0, 3.0),
        snapping(),
    );
    assert_eq!(camera.up(), Vec3::Z);
    camera.update(&orbit(100.0, 0.0), 1.0 / 60.0, &view());
    let expected = DVec3::new(-5.0 * 0.5f64.sin(), -5.0 * 0.5f64.cos(), 1.0);
    assert_near(camera.eye(), expected, 1e-6);
    camera.update(&orbit(0.0, 100.0), 1.0 / 60.0, &view());
    assert!(camera.eye().z > 1.0, "dragging down lifts the eye along +Z");
    camera.update(&orbit(0.0, 1e9), 1.0 / 60.0, &view());
    assert_drawable(&camera);
}

#[test]
fn nan_and_huge_input_keep_the_camera_drawable() {
    let degenerate = [
        (DVec3::ONE, DVec3::ONE, Vec3::Y),
        (DVec3::new(0.0, 5.0, 0.0), DVec3::ZERO, Vec3::Y),
        (DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, Vec3::ZERO),
    ];
    let huge = [
        orbit(1e30, -1e30),
        orbit(f32::NAN, 0.0),
        orbit(f32::MAX, f32::INFINITY),
        CameraInput {
            pan_drag: Vec2::splat(f32::MAX),
            zoom_steps: 1e6,
            ..CameraInput::default()
        },
        CameraInput {
            pan_drag: Vec2::new(f32::NAN, 1.0),
            zoom_steps: -1e6,
            fly_move: Vec3::splat(1e30),
            toggle_fly: true,
            ..CameraInput::default()
        },
        CameraInput {
            zoom_steps: f32::NAN,
            fly_move: Vec3::new(f32::NAN, 1.0, 1.0),
            frame_all: true,
            ..CameraInput::default()
        },
        CameraInput::default(),
    ];
    let views = [
        view(),
        ViewInfo {
            fov_y_degrees: f32::NAN,
            aspect: 0.0,
            viewport_height_px: 0.0,
            scene_bounds: Some((DVec3::splat(f64::NAN), DVec3::ONE)),
        },
        ViewInfo {
            fov_y_degrees: 180.0,
            aspect: f32::INFINITY,
            viewport_height_px: 1e-30,
            scene_bounds: Some((DVec3::splat(-1e30), DVec3::splat(1e30))),
        },
    ];
    for (eye, target, up) in degenerate {
        let mut camera = CameraController::new(eye, target, up);
        assert_drawable(&camera);
        for view in &views {
            for input in &huge {
                for dt in [f64::NAN, -1.0, 0.0, 1.0 / 60.0, 1e9] {
                    camera.update(input, dt, view);
                    assert_drawable(&camera);
                    assert!(camera.pose().yaw.abs() <= PI);
                }
            }
        }
    }
}

#[test]
fn nan_or_negative_dt_leaves_the_shown_camera_unchanged() {
    let mut camera = smoothing_controller(CameraMode::Orbit);
    let start = camera.pose();
    for dt in [f64::NAN, -1.0, f64::NEG_INFINITY] {
        camera.update(&CameraInput::default(), dt, &view());
        assert_eq!(camera.pose(), start, "dt {dt}");
    }
}
