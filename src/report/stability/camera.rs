//! Cases of the camera: views the scene file cannot ask for (eye on the target, up along the
//! view, no field of view), the widest one it can, and smoothing over frame times of 0 and 10 s.

use glam::{DVec3, Vec3};

use super::Case;
use super::probe::{LIGHT, QUAD, ensure, matches_reference, object, refused, scene};
use crate::core::camera::{CameraController, CameraInput, ViewInfo};

pub(super) fn eye_equal_to_target() -> Case {
    Case {
        name: "camera eye equal to target",
        handling: "refused: the view has no direction",
        run: |gpu| {
            refused(
                gpu,
                &[],
                &scene("eye: (1, 1, 1), target: (1, 1, 1)", LIGHT, ""),
                "camera.eye equals camera.target",
            )
        },
    }
}

pub(super) fn up_parallel_to_the_view() -> Case {
    Case {
        name: "up parallel to the view direction",
        handling: "refused: the look-at basis is undefined (the interactive camera's pitch limit keeps it from happening while orbiting)",
        run: |gpu| {
            refused(
                gpu,
                &[],
                &scene(
                    "eye: (0, 5, 0), target: (0, 0, 0), up: (0, 1, 0)",
                    LIGHT,
                    "",
                ),
                "camera.up is zero or parallel",
            )
        },
    }
}

pub(super) fn fov_zero() -> Case {
    Case {
        name: "fov 0 degrees",
        handling: "refused: the projection needs 0 < fov < 180",
        run: |gpu| {
            refused(
                gpu,
                &[],
                &scene("eye: (0, 0, 4), target: (0, 0, 0), fov_y: 0", LIGHT, ""),
                "camera.fov_y 0 must lie strictly between 0 and 180",
            )
        },
    }
}

pub(super) fn fov_179() -> Case {
    Case {
        name: "fov 179 degrees",
        handling: "allowed: tan(89.5°) is finite; the view is an extreme wide angle",
        // At 179 degrees the view is 229 units high one unit away: the quad is made big.
        run: |gpu| {
            matches_reference(
                gpu,
                &[("q.obj", QUAD)],
                &scene(
                    "eye: (0, 0, 1), target: (0, 0, 0), fov_y: 179",
                    LIGHT,
                    &object("q.obj", "transform: (scale: (100, 100, 1))"),
                ),
                (64, 64),
            )
        },
    }
}

pub(super) fn smoothing_over_extreme_frame_times() -> Case {
    Case {
        name: "camera smoothing with frame times 0 and 10 s",
        handling: "exact exponential decay: dt = 0 leaves the view, a huge dt lands on the goal (5 wheel steps of 0.9 from distance 4), never past it",
        run: |_| {
            let view = ViewInfo {
                fov_y_degrees: 45.0,
                aspect: 1.0,
                viewport_height_px: 600.0,
                scene_bounds: None,
            };
            let mut camera = CameraController::new(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, Vec3::Y);
            let start = camera.eye();
            let zoom = CameraInput {
                zoom_steps: 5.0,
                ..Default::default()
            };
            camera.update(&zoom, 0.0, &view);
            ensure(camera.eye() == start, || "dt = 0 moved the camera".into())?;
            camera.update(&CameraInput::default(), 10.0, &view);
            let goal = 4.0 * 0.9f64.powi(5);
            let distance = camera.eye().length();
            ensure(
                camera.is_settled() && (distance - goal).abs() < 1e-12,
                || format!("after 10 s the distance is {distance}, the goal {goal}"),
            )?;
            Ok(format!(
                "dt 0: unmoved; dt 10 s: settled at exactly {goal:.6}"
            ))
        },
    }
}
