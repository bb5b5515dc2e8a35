//! The state machine that turns [`CameraInput`] into poses: orbit, pan, zoom, fly, frame-all and
//! reset change the goal; the shown pose glides toward it by exact exponential decay.

use std::f64::consts::{FRAC_PI_2, LN_2};

use glam::{DVec3, Vec2, Vec3};

use super::input::{CameraInput, CameraMode};
use super::settings::ControllerSettings;
use super::view::{OrbitPose, UpBasis, ViewInfo, wrap_angle};

/// The steepest pitch any setting may ask for: the view must never be parallel to up.
const MAX_PITCH: f64 = FRAC_PI_2 - 1e-3;
/// The smallest distance any setting may ask for: eye and target must stay apart.
const SMALLEST_DISTANCE: f64 = 1e-6;
/// How close the eye may come to the target per unit of the target's distance from the origin.
/// The `Camera` is f64, so both points are rounded to 2⁻⁵² of a coordinate: this keeps them
/// 2¹² rounding steps apart, so the view direction is good to far below the pitch margin.
const SMALLEST_DISTANCE_PER_UNIT_FROM_ORIGIN: f64 = 1.0 / (1u64 << 40) as f64;
/// How far from the origin the target may go and the farthest the eye may sit from it: beyond
/// any scene, and small enough that f64 still places points a ten-thousandth of a unit apart.
const WORLD_LIMIT: f64 = 1e12;
/// The longest frame fly movement is applied over: a stalled frame (a breakpoint, a suspended
/// laptop) must not fling the camera across the world.
const MAX_FLY_STEP_SECONDS: f64 = 0.25;
/// How close the shown camera must be to the goal to be snapped onto it, in radians or
/// fractions of the distance: far below a pixel in any window a viewer shows.
const SETTLE_TOLERANCE: f64 = 1e-5;

pub struct CameraController {
    settings: ControllerSettings,
    basis: UpBasis,
    mode: CameraMode,
    home: OrbitPose,
    /// Where the input has put the camera.
    goal: OrbitPose,
    /// Where the camera is shown, easing toward `goal`.
    current: OrbitPose,
}

impl CameraController {
    pub fn new(eye: DVec3, target: DVec3, up: Vec3) -> Self {
        Self::with_settings(eye, target, up, ControllerSettings::default())
    }

    /// Home is the given pose (with its pitch and distance limited by the settings); a zero up
    /// means +Y, and an eye on the target looks along the horizontal.
    pub fn with_settings(
        eye: DVec3,
        target: DVec3,
        up: Vec3,
        settings: ControllerSettings,
    ) -> Self {
        let up = up.as_dvec3().try_normalize().unwrap_or(DVec3::Y);
        let to_target = target - eye;
        let forward = to_target
            .try_normalize()
            .unwrap_or_else(|| up.any_orthonormal_vector());
        let front = (forward - up * forward.dot(up))
            .try_normalize()
            .unwrap_or_else(|| up.any_orthonormal_vector());
        let pose = OrbitPose {
            target,
            yaw: 0.0,
            pitch: forward.dot(up).clamp(-1.0, 1.0).asin(),
            distance: to_target.length(),
        };
        let mut controller = Self {
            settings,
            basis: UpBasis {
                up,
                front,
                left: up.cross(front),
            },
            mode: CameraMode::Orbit,
            home: pose,
            goal: pose,
            current: pose,
        };
        controller.home = controller.constrained(pose);
        controller.goal = controller.home;
        controller.current = controller.home;
        controller
    }

    /// Applies the input to the goal, then eases the shown camera toward it over `dt` seconds;
    /// a negative or NaN `dt` counts as 0.
    pub fn update(&mut self, input: &CameraInput, dt: f64, view: &ViewInfo) {
        let dt = if dt > 0.0 { dt } else { 0.0 };
        self.apply(&input.sanitized(), dt, view);
        self.smooth(dt);
    }

    pub fn eye(&self) -> DVec3 {
        self.basis.eye_of(&self.current)
    }

    pub fn target(&self) -> DVec3 {
        self.current.target
    }

    /// The scene camera's up, normalised.
    pub fn up(&self) -> Vec3 {
        self.basis.up.as_vec3()
    }

    /// The shown pose.
    pub fn pose(&self) -> OrbitPose {
        self.current
    }

    pub fn mode(&self) -> CameraMode {
        self.mode
    }

    /// Shows the camera at `eye` looking at `target` at once, keeping the mode, the settings and
    /// home: for a camera something else moves (an animation), so that input then starts from
    /// where it is. An eye on the target leaves the camera where it was.
    pub fn place(&mut self, eye: DVec3, target: DVec3) {
        let Some(forward) = (target - eye).try_normalize() else {
            return;
        };
        let basis = self.basis;
        let pose = OrbitPose {
            target,
            yaw: forward.dot(basis.left).atan2(forward.dot(basis.front)),
            pitch: forward.dot(basis.up).clamp(-1.0, 1.0).asin(),
            distance: (target - eye).length(),
        };
        self.current = self.constrained(pose);
        self.goal = self.current;
    }

    /// The shown camera has reached the goal: until the next input, the viewer need not redraw.
    pub fn is_settled(&self) -> bool {
        self.current == self.goal
    }

    fn apply(&mut self, input: &CameraInput, dt: f64, view: &ViewInfo) {
        if input.toggle_fly {
            self.mode = match self.mode {
                CameraMode::Orbit => CameraMode::Fly,
                CameraMode::Fly => CameraMode::Orbit,
            };
        }
        if input.reset {
            self.goal = self.home;
            self.mode = CameraMode::Orbit;
        }
        if input.frame_all {
            self.frame_all(view);
        }
        self.turn(input.orbit_drag);
        self.pan(input.pan_drag, view);
        self.zoom(input.zoom_steps);
        if self.mode == CameraMode::Fly {
            self.fly(input.fly_move, dt, view);
        }
        self.goal = self.constrained(self.goal);
    }

    /// Fits the bounding sphere in the view, keeping the direction the camera looks in.
    fn frame_all(&mut self, view: &ViewInfo) {
        let (Some((centre, radius)), Some(half_fov)) =
            (view.bounding_sphere(), view.narrowest_half_fov())
        else {
            return;
        };
        self.goal.target = centre;
        // The eye's tangents to the sphere then run along the edge of the narrower fov; a point
        // (radius 0) ends up at the minimum distance.
        self.goal.distance = radius / half_fov.sin();
    }

    /// Drag right turns the view right and drag down turns it down: in orbit the camera swings
    /// the other way round the target, so the scene turns with the mouse; in fly the view
    /// follows the mouse as in a first-person game.
    fn turn(&mut self, drag: Vec2) {
        // Skipped when still, so fly mode's eye round trip cannot creep the target.
        if drag == Vec2::ZERO {
            return;
        }
        let eye = self.basis.eye_of(&self.goal);
        let speed = self.settings.orbit_radians_per_pixel;
        let turned = self.constrained(OrbitPose {
            yaw: self.goal.yaw - f64::from(drag.x) * speed,
            pitch: self.goal.pitch - f64::from(drag.y) * speed,
            ..self.goal
        });
        self.goal = match self.mode {
            CameraMode::Orbit => turned,
            CameraMode::Fly => OrbitPose {
                target: eye + self.basis.forward(turned.yaw, turned.pitch) * turned.distance,
                ..turned
            },
        };
    }

    fn pan(&mut self, drag: Vec2, view: &ViewInfo) {
        let Some(pixel_height) = view.pixel_height_at(self.goal.distance) else {
            return;
        };
        let units_per_pixel = pixel_height * self.settings.pan_speed;
        let axes = self.basis.axes(&self.goal);
        // The scene follows the cursor, so the camera moves against it; screen y points down.
        self.goal.target +=
            (axes.up * f64::from(drag.y) - axes.right * f64::from(drag.x)) * units_per_pixel;
    }

    fn zoom(&mut self, steps: f32) {
        // Overflow to infinity or underflow to 0 is fine: `constrained` clamps it.
        let scaled = self.goal.distance * self.settings.zoom_per_step.powf(f64::from(steps));
        if !scaled.is_nan() {
            self.goal.distance = scaled;
        }
    }

    fn fly(&mut self, movement: Vec3, dt: f64, view: &ViewInfo) {
        let scene_radius = match view.bounding_sphere() {
            Some((_, radius)) if radius > 0.0 => radius,
            _ => self.home.distance,
        };
        let axes = self.basis.axes(&self.goal);
        let movement = movement.as_dvec3();
        let direction = axes.right * movement.x + axes.up * movement.y + axes.forward * movement.z;
        self.goal.target += direction
            * self.settings.fly_radii_per_second
            * scene_radius
            * dt.min(MAX_FLY_STEP_SECONDS);
    }

    /// Eases `current` toward `goal` by the exact exponential decay of the gap, so the path does
    /// not depend on the frame rate: two frames of dt/2 land where one frame of dt does.
    fn smooth(&mut self, dt: f64) {
        if dt == 0.0 || self.current == self.goal {
            return;
        }
        let half_life = self.settings.smoothing_half_life_seconds;
        let remaining = if half_life > 0.0 {
            (-dt * LN_2 / half_life).exp()
        } else {
            0.0
        };
        if remaining == 0.0 {
            self.current = self.goal;
            return;
        }
        let (goal, current) = (self.goal, self.current);
        // Written from the goal back, so the result never passes it.
        let approach = |goal: f64, gap: f64| goal - gap * remaining;
        let yaw = wrap_angle(approach(goal.yaw, wrap_angle(goal.yaw - current.yaw)));
        let pitch = approach(goal.pitch, goal.pitch - current.pitch);
        // Zoom is exponential in distance, so distance eases in log space.
        let distance = goal.distance * (current.distance / goal.distance).powf(remaining);
        let target = match self.mode {
            CameraMode::Orbit => goal.target - (goal.target - current.target) * remaining,
            // Fly turns about the eye, so the eye is what eases and the target hangs off it.
            CameraMode::Fly => {
                let goal_eye = self.basis.eye_of(&goal);
                let eye = goal_eye - (goal_eye - self.basis.eye_of(&current)) * remaining;
                eye + self.basis.forward(yaw, pitch) * distance
            }
        };
        // Easing a long pan from close in, the target leaves the origin faster than the distance
        // grows: the shown pose must keep the distance margin too.
        let next = self.constrained(OrbitPose {
            target,
            yaw,
            pitch,
            distance,
        });
        self.current = if within_settle_tolerance(&next, &goal) {
            goal
        } else {
            next
        };
    }

    /// The pose limited to what the settings allow and a look-at matrix can take.
    #[expect(
        clippy::manual_clamp,
        reason = "`max` then `min`, unlike `clamp`, neither panics on odd settings nor passes NaN through"
    )]
    fn constrained(&self, pose: OrbitPose) -> OrbitPose {
        let pitch_limit = self.settings.pitch_limit_radians.min(MAX_PITCH).max(0.0);
        let target = pose
            .target
            .map(|coordinate| coordinate.max(-WORLD_LIMIT).min(WORLD_LIMIT));
        let min_distance = self
            .settings
            .min_distance
            .max(SMALLEST_DISTANCE)
            .max(target.abs().max_element() * SMALLEST_DISTANCE_PER_UNIT_FROM_ORIGIN);
        let max_distance = self
            .settings
            .max_distance
            .min(WORLD_LIMIT)
            .max(min_distance);
        OrbitPose {
            target,
            yaw: wrap_angle(pose.yaw),
            pitch: pose.pitch.max(-pitch_limit).min(pitch_limit),
            distance: pose.distance.max(min_distance).min(max_distance),
        }
    }
}

fn within_settle_tolerance(pose: &OrbitPose, goal: &OrbitPose) -> bool {
    wrap_angle(pose.yaw - goal.yaw).abs() <= SETTLE_TOLERANCE
        && (pose.pitch - goal.pitch).abs() <= SETTLE_TOLERANCE
        && (pose.distance / goal.distance).ln().abs() <= SETTLE_TOLERANCE
        && pose.target.distance(goal.target) <= SETTLE_TOLERANCE * goal.distance
}

#[cfg(test)]
mod tests;
