//! A bare OBJ opened as a scene: `phong view bunny.obj` works without a RON file.
//!
//! The scene made for it holds the model with its MTL materials, read as sRGB and smooth where
//! the file gives no normals, a key and a fill light, and a camera that frames the model's
//! bounds from a three-quarter view with near and far fitted to them. Owns only that
//! description (and its RON text, for `phong init`); reading the model is the loader's.

use std::path::{Path, PathBuf};

use glam::DVec3;

use super::{AssetCache, LoadedScene, loader};
use crate::core::color::ColorMode;
use crate::core::error::{InputError, Problems};
use crate::scene::{
    CameraDesc, DEFAULT_BACKGROUND, DirectionalLightDesc, Groups, LightDesc, Normals, ObjectDesc,
    SceneDesc, TransformDesc,
};

/// Whether `path` names a model rather than a scene file: by its extension, `.obj` in any case.
pub fn is_model(path: &Path) -> bool {
    has_extension(path, "obj")
}

/// Whether `path` is named as a scene file is: `.ron`, in any case.
pub fn is_scene_file(path: &Path) -> bool {
    has_extension(path, "ron")
}

fn has_extension(path: &Path, extension: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(extension))
}

/// Where a model without normals of its own keeps its edges: faces meeting at more than this are
/// lit apart. 60° keeps a box's edges and smooths a scanned surface.
const SMOOTHING_CREASE_DEGREES: f32 = 60.0;

/// The field of view the framing camera has, in degrees.
const FOV_Y: f32 = 40.0;

/// The way the framing camera looks from the model's centre: front right, above, as product
/// shots and F3D's default view do.
const VIEW_FROM: DVec3 = DVec3::new(0.55, 0.45, 1.0);

/// Loads the model at `path` into the scene made for it.
pub(super) fn load(path: &Path, cache: &mut AssetCache) -> Result<LoadedScene, Problems> {
    cache.begin_load(path);
    let mut loaded = loader::load_model(description(path), path, cache)?;
    let bounds = loaded
        .objects
        .iter()
        .flat_map(|o| &o.parts)
        .filter_map(|part| part.mesh.bounds())
        .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)));
    if let Some((lo, hi)) = bounds {
        let camera = framing(lo.as_dvec3(), hi.as_dvec3());
        // near and far are f32, as the GPU's depth is: a model spanning near f32's own range
        // cannot be framed, and a camera it cannot validate would only fail later.
        if !(camera.near.is_finite() && camera.far.is_finite()) {
            return Err(InputError::new(
                path,
                format!(
                    "the model spans {:.3e} to {:.3e}: too large for a camera to frame (its far plane passes the largest f32); scale it down",
                    lo.min_element(),
                    hi.max_element()
                ),
            )
            .into());
        }
        loaded.desc.camera = camera;
    }
    Ok(loaded)
}

/// The lights of a model's scene, each with why it is there.
const LIGHTS: [(&str, DirectionalLightDesc); 2] = [
    (
        "The key light, from above the camera's right shoulder.",
        DirectionalLightDesc {
            direction: [-0.5, -0.8, -0.6],
            ambient: [0.2; 3],
            diffuse: [0.8; 3],
            specular: [0.6; 3],
            shadows: false,
        },
    ),
    (
        "The fill, from behind and below on the other side: no side is black as the view goes round.",
        DirectionalLightDesc {
            direction: [0.6, 0.3, 0.7],
            ambient: [0.0; 3],
            diffuse: [0.35; 3],
            specular: [0.0; 3],
            shadows: false,
        },
    ),
];

/// The scene for a model, its camera still to be fitted to the model's bounds.
fn description(path: &Path) -> SceneDesc {
    let file_name = path.file_name().map_or_else(PathBuf::new, PathBuf::from);
    SceneDesc {
        camera: framing(DVec3::splat(-1.0), DVec3::splat(1.0)),
        background: DEFAULT_BACKGROUND,
        // MTL colours are sRGB values, as Blender and three.js read them.
        color: ColorMode::Srgb,
        shading: Default::default(),
        lights: LIGHTS
            .iter()
            .map(|(_, light)| LightDesc::Directional(light.clone()))
            .collect(),
        objects: vec![ObjectDesc {
            name: None,
            obj: file_name,
            groups: Groups::Auto,
            normals: Normals::Smooth(SMOOTHING_CREASE_DEGREES),
            transform: TransformDesc::default(),
            material: None,
            parts: Default::default(),
            animations: Vec::new(),
            part_animations: Default::default(),
        }],
    }
}

/// A model's scene, as loading the model made it, as the commented RON file `phong init`
/// writes: the same description, with `obj` as given, so the file loads into exactly this scene.
pub fn scene_ron(scene: &SceneDesc, obj: &Path) -> String {
    let position = |v: [f64; 3]| format!("({:?}, {:?}, {:?})", v[0], v[1], v[2]);
    let colour = |v: [f32; 3]| format!("({:?}, {:?}, {:?})", v[0], v[1], v[2]);
    let camera = &scene.camera;
    let lights: String = LIGHTS
        .iter()
        .map(|(why, light)| {
            format!(
                "        // {why}\n        Directional(direction: {}, ambient: {}, diffuse: {}, specular: {}),\n",
                position(light.direction),
                colour(light.ambient),
                colour(light.diffuse),
                colour(light.specular)
            )
        })
        .collect();
    let object = &scene.objects[0];
    format!(
        "// The scene `phong init` made for {name}. Edit it and open it with `phong view`, which
// reloads it as you save; docs/scene-format.md documents every field.
Scene(
    // Frames the model's bounds from the front right and above; near and far hold them.
    camera: (
        eye: {eye},
        target: {target},
        up: {up},
        fov_y: {fov:?},
        near: {near:?},
        far: {far:?},
    ),
    background: {background},
    // MTL colours are sRGB values, as Blender and three.js read them (Direct: as the original
    // program did).
    color: {color:?},
    shading: {shading:?}, // or BlinnPhong
    lights: [
{lights}    ],
    objects: [
        (
            obj: {obj:?},
            groups: {groups:?}, // how `g` lines name parts: Auto, Standard or Closing
            // Faces without normals in the file are smoothed, split where they meet at more
            // than this many degrees; File keeps them flat.
            normals: {normals:?},
            // material: Preset(\"gold\"), // one preset for every part; by default the MTL's
        ),
    ],
)
",
        name = obj.file_name().unwrap_or_default().to_string_lossy(),
        eye = position(camera.eye),
        target = position(camera.target),
        up = position(camera.up),
        fov = camera.fov_y,
        near = camera.near,
        far = camera.far,
        background = colour(scene.background),
        color = scene.color,
        shading = scene.shading,
        obj = obj.to_string_lossy(),
        groups = object.groups,
        normals = object.normals,
    )
}

/// A camera seeing the whole box `lo..hi`: its bounding sphere fits the vertical field of view,
/// and near and far hold the sphere with room to zoom.
pub fn framing(lo: DVec3, hi: DVec3) -> CameraDesc {
    let center = (lo + hi) * 0.5;
    // A flat or point-sized model still gets a view of some size.
    let radius = ((hi - lo).length() * 0.5)
        .max(center.length() * 1e-9)
        .max(1e-9);
    let distance = radius / (f64::from(FOV_Y).to_radians() * 0.5).sin() * 1.05;
    let eye = center + VIEW_FROM.normalize() * distance;
    CameraDesc {
        eye: eye.into(),
        target: center.into(),
        up: [0.0, 1.0, 0.0],
        fov_y: FOV_Y,
        near: ((distance - radius) * 0.5).max(distance * 1e-4) as f32,
        far: ((distance + radius) * 4.0) as f32,
        animations: Vec::new(),
        target_animations: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_framing_camera_holds_the_whole_box_between_near_and_far_and_inside_the_view() {
        for (lo, hi) in [
            (DVec3::splat(-1.0), DVec3::splat(1.0)),
            (
                DVec3::new(1e6, 2e6, 0.0),
                DVec3::new(1e6 + 1e-3, 2e6 + 5e-4, 1e-3),
            ),
            (DVec3::new(-0.1, 0.0, -0.1), DVec3::new(0.1, 0.0, 0.1)),
        ] {
            let camera = framing(lo, hi);
            let eye = DVec3::from(camera.eye);
            let target = DVec3::from(camera.target);
            let forward = (target - eye).normalize();
            let half_fov = f64::from(camera.fov_y).to_radians() * 0.5;
            for corner in crate::core::mesh::box_corners(lo, hi) {
                let to_corner = corner - eye;
                let depth = to_corner.dot(forward);
                assert!(
                    depth > f64::from(camera.near) && depth < f64::from(camera.far),
                    "{corner} at depth {depth} outside {}..{}",
                    camera.near,
                    camera.far
                );
                let off_axis = (to_corner - forward * depth).length() / depth;
                assert!(off_axis < half_fov.tan(), "{corner} is outside the view");
            }
        }
    }
}
