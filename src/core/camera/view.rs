//! The camera's pose about its target and the geometry worked from it: view directions, the
//! eye, and what the window and the scene's bounds allow.

use std::f64::consts::{PI, TAU};

use glam::DVec3;

/// What the controller needs to know about the window and the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewInfo {
    pub fov_y_degrees: f32,
    /// Width over height.
    pub aspect: f32,
    pub viewport_height_px: f32,
    /// The scene's axis-aligned bounds as (min, max); `None` for an empty scene.
    pub scene_bounds: Option<(DVec3, DVec3)>,
}

impl ViewInfo {
    fn tan_half_fov_y(&self) -> Option<f64> {
        let fov = f64::from(self.fov_y_degrees);
        (fov > 0.0 && fov < 180.0).then(|| (fov.to_radians() / 2.0).tan())
    }

    /// The height one pixel covers at `distance` from the eye.
    pub(super) fn pixel_height_at(&self, distance: f64) -> Option<f64> {
        let viewport_height = f64::from(self.viewport_height_px);
        let tan_half_fov_y = self.tan_half_fov_y()?;
        (viewport_height > 0.0).then(|| 2.0 * distance * tan_half_fov_y / viewport_height)
    }

    /// The smaller of the vertical and horizontal half-angles of the view, in radians.
    pub(super) fn narrowest_half_fov(&self) -> Option<f64> {
        let tan_half_y = self.tan_half_fov_y()?;
        let aspect = f64::from(self.aspect);
        (aspect > 0.0 && aspect.is_finite()).then(|| tan_half_y.min(tan_half_y * aspect).atan())
    }

    /// Centre and radius of the sphere through the corners of the scene bounds.
    pub(super) fn bounding_sphere(&self) -> Option<(DVec3, f64)> {
        let (min, max) = self.scene_bounds?;
        (min.is_finite() && max.is_finite() && min.cmple(max).all())
            .then(|| ((min + max) / 2.0, (max - min).length() / 2.0))
    }
}

/// How much of the view's half-height (or half-width) a framed model may reach: a margin round it.
pub const FRAMED_SHARE: f64 = 0.9;

/// The view directions a framing looks along.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Framing {
    /// The way the camera looks.
    pub forward: DVec3,
    /// Above, on screen.
    pub up: DVec3,
    pub tan_half_fov_y: f64,
    /// Width over height.
    pub aspect: f64,
}

impl Framing {
    /// Where to look and from how far so every one of `points` lies within [`FRAMED_SHARE`] of
    /// the view, the points' projection centred in it: the model fitted to the view, as F3D frames
    /// one, rather than its bounding sphere (which leaves a long or flat model small). Points may
    /// be every vertex of a model, or the corners of its bounds. `None` where the directions or
    /// the view give no fit, or there are no finite points.
    pub fn fit<P>(&self, points: P) -> Option<(DVec3, f64)>
    where
        P: IntoIterator<Item = DVec3> + Clone,
    {
        let forward = self.forward.try_normalize()?;
        let right = forward.cross(self.up).try_normalize()?;
        let axes = (right, right.cross(forward), forward);
        let tan_y = self.tan_half_fov_y * FRAMED_SHARE;
        let tan_x = tan_y * self.aspect;
        if !(tan_y > 0.0 && tan_x > 0.0 && tan_x.is_finite()) {
            return None;
        }
        let reach = Reach::of(points.clone(), axes, (tan_x, tan_y))?;
        // Fitted about the bounds' centre, then about the middle of what that view shows, so
        // a lopsided model is not pushed to one side.
        let mut centre = (reach.lo + reach.hi) * 0.5;
        let floor = (reach.hi - reach.lo).length() * 1e-3;
        for _ in 0..2 {
            let distance = reach.fitting_distance(centre)?.max(floor);
            let (mid_x, mid_y) = projected_middle(points.clone(), centre, distance, axes)?;
            centre += (axes.0 * mid_x + axes.1 * mid_y) * distance;
        }
        let distance = reach.fitting_distance(centre)?.max(floor);
        (distance.is_finite() && distance > 0.0).then_some((centre, distance))
    }
}

/// What one pass over the points leaves to fit them from: their bounds, and how far they reach
/// toward each side of the view. The eye `distance` before a centre `c` sees a point within the
/// view's tangents when, for each side's direction `a` (`±up / tan_y − forward` and
/// `±right / tan_x − forward`), `a · (p − c) ≤ distance`: so the greatest `a · p` over the
/// points, found once, gives the least distance for any centre without another pass.
struct Reach {
    lo: DVec3,
    hi: DVec3,
    /// A point of the model, which the reaches are measured from: far from the origin they keep
    /// their digits.
    origin: DVec3,
    /// Each side's direction, with the greatest `a · (p − origin)` over the points.
    sides: [(DVec3, f64); 4],
}

impl Reach {
    /// `None` without a finite point.
    fn of(
        points: impl IntoIterator<Item = DVec3>,
        (right, up, forward): (DVec3, DVec3, DVec3),
        (tan_x, tan_y): (f64, f64),
    ) -> Option<Self> {
        let mut points = points.into_iter().filter(|p| p.is_finite());
        let origin = points.next()?;
        let directions = [
            up / tan_y - forward,
            -up / tan_y - forward,
            right / tan_x - forward,
            -right / tan_x - forward,
        ];
        let mut reach = Self {
            lo: origin,
            hi: origin,
            origin,
            sides: directions.map(|a| (a, 0.0)),
        };
        for point in points {
            reach.lo = reach.lo.min(point);
            reach.hi = reach.hi.max(point);
            let offset = point - origin;
            for (a, most) in &mut reach.sides {
                *most = most.max(a.dot(offset));
            }
        }
        Some(reach)
    }

    /// The least distance before `centre` along the view from which every point is within the
    /// view's tangents.
    fn fitting_distance(&self, centre: DVec3) -> Option<f64> {
        let from_origin = centre - self.origin;
        let distance = self
            .sides
            .iter()
            .map(|(a, most)| most - a.dot(from_origin))
            .fold(f64::NEG_INFINITY, f64::max);
        distance.is_finite().then_some(distance)
    }
}

/// The middle of the points' projection seen from `distance` before `centre`, in tangents of
/// the view's axis.
fn projected_middle(
    points: impl IntoIterator<Item = DVec3>,
    centre: DVec3,
    distance: f64,
    (right, up, forward): (DVec3, DVec3, DVec3),
) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for point in points.into_iter().filter(|p| p.is_finite()) {
        let offset = point - centre;
        let depth = distance + offset.dot(forward);
        if depth <= 0.0 {
            continue;
        }
        for (axis, along) in [right, up].into_iter().enumerate() {
            let tangent = offset.dot(along) / depth;
            lo[axis] = lo[axis].min(tangent);
            hi[axis] = hi[axis].max(tangent);
        }
    }
    let middle = |axis: usize| (lo[axis] + hi[axis]) * 0.5;
    (lo[0] <= hi[0] && lo[1] <= hi[1]).then(|| (middle(0), middle(1)))
}

/// A camera pose about a target: the eye sits `distance` behind `target` along the view
/// direction, which is turned `yaw` radians about the up axis from the initial view and
/// `pitch` radians above the horizontal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitPose {
    pub target: DVec3,
    pub yaw: f64,
    pub pitch: f64,
    pub distance: f64,
}

/// The directions yaw and pitch are measured in: `front` is the horizontal direction at yaw 0,
/// `left = up × front` the one a positive yaw turns toward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct UpBasis {
    pub(super) up: DVec3,
    pub(super) front: DVec3,
    pub(super) left: DVec3,
}

impl UpBasis {
    pub(super) fn forward(&self, yaw: f64, pitch: f64) -> DVec3 {
        let horizontal = self.front * yaw.cos() + self.left * yaw.sin();
        horizontal * pitch.cos() + self.up * pitch.sin()
    }

    /// forward × up, normalised; written out so it stays exact however steep the pitch.
    pub(super) fn right(&self, yaw: f64) -> DVec3 {
        self.front * yaw.sin() - self.left * yaw.cos()
    }

    /// Where the eye sits for `pose`: `distance` behind the target along the view.
    pub(super) fn eye_of(&self, pose: &OrbitPose) -> DVec3 {
        pose.target - self.forward(pose.yaw, pose.pitch) * pose.distance
    }

    pub(super) fn axes(&self, pose: &OrbitPose) -> ViewAxes {
        let forward = self.forward(pose.yaw, pose.pitch);
        let right = self.right(pose.yaw);
        ViewAxes {
            right,
            up: right.cross(forward),
            forward,
        }
    }
}

/// The pose's view directions: right, up on screen, forward.
pub(super) struct ViewAxes {
    pub(super) right: DVec3,
    pub(super) up: DVec3,
    pub(super) forward: DVec3,
}

/// The same direction as `angle`, within ±π: yaw keeps its precision however far the user
/// spins, and smoothing takes the short way round. Leaves an angle already in range untouched,
/// so constraining a pose twice changes nothing.
pub(super) fn wrap_angle(angle: f64) -> f64 {
    if angle.abs() <= PI {
        angle
    } else if angle.is_finite() {
        let turned = angle.rem_euclid(TAU);
        if turned > PI { turned - TAU } else { turned }
    } else {
        0.0
    }
}
