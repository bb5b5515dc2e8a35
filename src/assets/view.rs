//! What the camera will see of a loaded scene, checked before anything is drawn: a scene that
//! loads but would show only background, or is cut by the far plane, gets a warning saying why.
//!
//! Only still objects are checked (an animated one may move into view), against the camera as
//! the scene file places it, and as if the image were three times wider than high: a warning
//! then holds for every window and `--width` a user is likely to choose.

use glam::{DMat4, DVec3};

use crate::core::mesh::{MeshData, Vertex, box_corners};
use crate::scene::CameraDesc;

use super::LoadedScene;

/// The widest image the side planes are checked for, width over height.
const WIDEST_ASPECT: f64 = 3.0;

/// Every reason the camera sees less of the scene than its author probably meant.
pub(super) fn warnings(scene: &LoadedScene) -> Vec<String> {
    let camera = &scene.desc.camera;
    if !camera.animations.is_empty() || !camera.target_animations.is_empty() {
        return Vec::new();
    }
    let view = View::of(camera);
    let seen = Survey::of(&view, still_parts(scene, &view));
    if seen.surveyed == 0 {
        return Vec::new();
    }
    let (near, far) = (view.near, view.far);
    let mut warnings = Vec::new();
    let at = format!(
        "the camera at {:?} looking at {:?}",
        camera.eye, camera.target
    );
    if seen.in_view == 0 {
        warnings.push(if seen.too_far > 0 {
            format!(
                "nothing is drawn: every part lies beyond camera.far {far} of {at}; raise far or move the camera closer"
            )
        } else if seen.too_near > 0 {
            format!(
                "nothing is drawn: every part lies nearer than camera.near {near} to {at}; lower near or move the camera back"
            )
        } else {
            format!(
                "nothing is drawn: no part lies inside the view of {at} (fov_y {}°); `phong inspect` prints each object's bounds",
                camera.fov_y
            )
        });
    } else if seen.deepest > far {
        warnings.push(format!(
            "camera.far {far} cuts the scene, which reaches {} ahead of the camera: parts beyond it are not drawn",
            (seen.deepest * 1e3).round() / 1e3
        ));
    }
    if seen.in_view > 0 && seen.cut_by_near {
        warnings.push(format!(
            "camera.near {near} cuts away parts nearer than it in the view of {at}: lower near or move the camera back"
        ));
    }
    warnings
}

/// The camera's view space (x right, y up, z the depth ahead) and the planes that bound it.
struct View {
    eye: DVec3,
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    tan_x: f64,
    tan_y: f64,
    near: f64,
    far: f64,
}

impl View {
    fn of(camera: &CameraDesc) -> Self {
        let eye = DVec3::from(camera.eye);
        let forward = (DVec3::from(camera.target) - eye).normalize();
        let right = forward.cross(DVec3::from(camera.up)).normalize();
        let tan_y = (f64::from(camera.fov_y).to_radians() / 2.0).tan();
        Self {
            eye,
            right,
            up: right.cross(forward),
            forward,
            tan_x: tan_y * WIDEST_ASPECT,
            tan_y,
            near: f64::from(camera.near),
            far: f64::from(camera.far),
        }
    }

    fn in_view_space(&self, p: DVec3) -> DVec3 {
        let d = p - self.eye;
        DVec3::new(d.dot(self.right), d.dot(self.up), d.dot(self.forward))
    }

    /// Vertex `v` of a mesh placed by `model`, in view space.
    fn vertex(&self, model: &DMat4, v: &Vertex) -> DVec3 {
        self.in_view_space(model.transform_point3(glam::Vec3::from(v.position).as_dvec3()))
    }
}

/// A still part: the corners of its own box in view space, its mesh and where it is placed.
struct StillPart<'a> {
    corners: [DVec3; 8],
    mesh: &'a MeshData,
    model: DMat4,
}

/// Made one at a time as the survey goes: a million parts held side by side would be half a
/// gigabyte on top of the loaded scene, at its peak.
fn still_parts<'a>(
    scene: &'a LoadedScene,
    view: &'a View,
) -> impl Iterator<Item = StillPart<'a>> + 'a {
    scene
        .objects
        .iter()
        .filter(|o| o.animations.is_empty() && o.part_animations.is_empty())
        .flat_map(move |object| {
            let model = object.transform.transform().matrix();
            object.parts.iter().filter_map(move |part| {
                let (lo, hi) = part.mesh.bounds()?;
                let corners = box_corners(lo.as_dvec3(), hi.as_dvec3())
                    .map(|corner| view.in_view_space(model.transform_point3(corner)));
                Some(StillPart {
                    corners,
                    mesh: &part.mesh,
                    model,
                })
            })
        })
}

/// Where the still parts lie against the view: a part is out of view when all its box's
/// corners lie beyond one plane.
#[derive(Default)]
struct Survey {
    surveyed: usize,
    in_view: usize,
    too_near: usize,
    too_far: usize,
    /// The farthest any vertex ahead reaches: the far plane cuts what lies beyond it.
    deepest: f64,
    /// Whether a vertex in view lies nearer than the near plane, which cuts it away.
    cut_by_near: bool,
}

impl Survey {
    fn of<'a>(view: &View, parts: impl Iterator<Item = StillPart<'a>>) -> Self {
        let (tan_x, tan_y, near, far) = (view.tan_x, view.tan_y, view.near, view.far);
        let mut seen = Self::default();
        for StillPart {
            corners,
            mesh,
            model,
        } in parts
        {
            seen.surveyed += 1;
            let out_by = |beyond: &dyn Fn(DVec3) -> bool| corners.iter().all(|c| beyond(*c));
            let sides = out_by(&|c| c.x > c.z.max(0.0) * tan_x)
                || out_by(&|c| -c.x > c.z.max(0.0) * tan_x)
                || out_by(&|c| c.y > c.z.max(0.0) * tan_y)
                || out_by(&|c| -c.y > c.z.max(0.0) * tan_y);
            if sides || out_by(&|c| c.z <= 0.0) {
                continue;
            }
            if corners.iter().any(|c| c.z > far) {
                // The box reaches past far: only the vertices tell whether the part does.
                seen.deepest = mesh
                    .vertices
                    .iter()
                    .fold(seen.deepest, |d, v| d.max(view.vertex(&model, v).z));
            }
            if corners.iter().any(|c| c.z > 0.0 && c.z < near) && !seen.cut_by_near {
                seen.cut_by_near = mesh.vertices.iter().any(|v| {
                    let c = view.vertex(&model, v);
                    c.z > 0.0 && c.z < near && c.x.abs() <= c.z * tan_x && c.y.abs() <= c.z * tan_y
                });
            }
            if out_by(&|c| c.z > far) {
                seen.too_far += 1;
            } else if out_by(&|c| c.z < near) {
                seen.too_near += 1;
            } else {
                seen.in_view += 1;
            }
        }
        seen
    }
}
