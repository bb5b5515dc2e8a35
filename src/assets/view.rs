//! What the camera will see of a loaded scene, checked before anything is drawn: a scene that
//! loads but would show only background, or is cut by the far plane, gets a warning saying why.
//!
//! Only still objects are checked (an animated one may move into view), against the camera as
//! the scene file places it, and as if the image were three times wider than high: a warning
//! then holds for every window and `--width` a user is likely to choose.

use glam::DVec3;

use crate::core::mesh::box_corners;

use super::LoadedScene;

/// The widest image the side planes are checked for, width over height.
const WIDEST_ASPECT: f64 = 3.0;

/// Every reason the camera sees less of the scene than its author probably meant.
pub(super) fn warnings(scene: &LoadedScene) -> Vec<String> {
    let camera = &scene.desc.camera;
    if !camera.animations.is_empty() || !camera.target_animations.is_empty() {
        return Vec::new();
    }
    let eye = DVec3::from(camera.eye);
    let forward = (DVec3::from(camera.target) - eye).normalize();
    let right = forward.cross(DVec3::from(camera.up)).normalize();
    let up = right.cross(forward);
    let tan_y = (f64::from(camera.fov_y).to_radians() / 2.0).tan();
    let tan_x = tan_y * WIDEST_ASPECT;
    let (near, far) = (f64::from(camera.near), f64::from(camera.far));
    let in_view_space = |p: DVec3| {
        let d = p - eye;
        DVec3::new(d.dot(right), d.dot(up), d.dot(forward))
    };
    // Each still part as the corners of its own box, moved into view space (x right, y up, z
    // the depth ahead): a part is out of view when they all lie beyond one plane.
    let parts: Vec<(Vec<DVec3>, &crate::core::mesh::MeshData, glam::DMat4)> = scene
        .objects
        .iter()
        .filter(|o| o.animations.is_empty() && o.part_animations.is_empty())
        .flat_map(|object| {
            let model = object.transform.transform().matrix();
            object.parts.iter().filter_map(move |part| {
                let (lo, hi) = part.mesh.bounds()?;
                let corners = box_corners(lo.as_dvec3(), hi.as_dvec3())
                    .iter()
                    .map(|&corner| in_view_space(model.transform_point3(corner)))
                    .collect();
                Some((corners, &*part.mesh, model))
            })
        })
        .collect();
    if parts.is_empty() {
        return Vec::new();
    }
    let out_by =
        |corners: &[DVec3], beyond: &dyn Fn(DVec3) -> bool| corners.iter().all(|c| beyond(*c));
    let mut in_view = 0;
    let (mut too_near, mut too_far) = (0, 0);
    // The farthest any vertex ahead reaches: the far plane cuts what lies beyond it; and
    // whether a vertex in view lies nearer than the near plane, which cuts it away.
    let mut deepest: f64 = 0.0;
    let mut cut_by_near = false;
    for (corners, mesh, model) in &parts {
        let sides = out_by(corners, &|c| c.x > c.z.max(0.0) * tan_x)
            || out_by(corners, &|c| -c.x > c.z.max(0.0) * tan_x)
            || out_by(corners, &|c| c.y > c.z.max(0.0) * tan_y)
            || out_by(corners, &|c| -c.y > c.z.max(0.0) * tan_y);
        if sides || out_by(corners, &|c| c.z <= 0.0) {
            continue;
        }
        if corners.iter().any(|c| c.z > far) {
            // The box reaches past far: only the vertices tell whether the part does.
            deepest = mesh.vertices.iter().fold(deepest, |d, v| {
                let p = model.transform_point3(glam::Vec3::from(v.position).as_dvec3());
                d.max(in_view_space(p).z)
            });
        }
        if corners.iter().any(|c| c.z > 0.0 && c.z < near) && !cut_by_near {
            cut_by_near = mesh.vertices.iter().any(|v| {
                let c =
                    in_view_space(model.transform_point3(glam::Vec3::from(v.position).as_dvec3()));
                c.z > 0.0 && c.z < near && c.x.abs() <= c.z * tan_x && c.y.abs() <= c.z * tan_y
            });
        }
        if out_by(corners, &|c| c.z > far) {
            too_far += 1;
        } else if out_by(corners, &|c| c.z < near) {
            too_near += 1;
        } else {
            in_view += 1;
        }
    }
    let mut warnings = Vec::new();
    let at = format!(
        "the camera at {:?} looking at {:?}",
        camera.eye, camera.target
    );
    if in_view == 0 {
        warnings.push(if too_far > 0 {
            format!(
                "nothing is drawn: every part lies beyond camera.far {far} of {at}; raise far or move the camera closer"
            )
        } else if too_near > 0 {
            format!(
                "nothing is drawn: every part lies nearer than camera.near {near} to {at}; lower near or move the camera back"
            )
        } else {
            format!(
                "nothing is drawn: no part lies inside the view of {at} (fov_y {}°); `phong inspect` prints each object's bounds",
                camera.fov_y
            )
        });
    } else if deepest > far {
        warnings.push(format!(
            "camera.far {far} cuts the scene, which reaches {} ahead of the camera: parts beyond it are not drawn",
            (deepest * 1e3).round() / 1e3
        ));
    }
    if in_view > 0 && cut_by_near {
        warnings.push(format!(
            "camera.near {near} cuts away parts nearer than it in the view of {at}: lower near or move the camera back"
        ));
    }
    warnings
}
