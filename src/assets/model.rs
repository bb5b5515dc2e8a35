//! A bare OBJ opened as a scene: `phong view bunny.obj` works without a RON file.
//!
//! The scene made for it holds the model with its MTL materials, read as sRGB and smooth where
//! the file gives no normals, a key and a fill light and a headlight, and a camera that fits the
//! model's vertices to the view from a three-quarter view with near and far fitted to them, all
//! standing on the up axis asked for. Owns only that
//! description (and its RON text, for `phong init`); reading the model is the loader's.

use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};

use super::{AssetCache, LoadedScene, loader};
use crate::core::camera::Framing;
use crate::core::color::ColorMode;
use crate::core::error::{InputError, Problems};
use crate::core::mesh::box_corners;
use crate::scene::{
    CameraDesc, DEFAULT_BACKGROUND, DirectionalLightDesc, Groups, HeadlightDesc, LightDesc,
    Normals, ObjectDesc, SceneDesc, TransformDesc,
};

/// Whether `path` names a model rather than a scene file: by its extension, `.obj` in any case.
pub fn is_model(path: &Path) -> bool {
    has_extension(path, "obj")
}

/// Whether `path` is named as a scene file is: `.ron`, in any case.
pub fn is_scene_file(path: &Path) -> bool {
    has_extension(path, "ron")
}

/// The 3D format other than OBJ and RON that `path`'s extension names: so a PLY handed over as a
/// scene is named as one rather than read as bad RON.
pub fn other_format_named(path: &Path) -> Option<&'static str> {
    const BY_EXTENSION: &[(&str, &str)] = &[
        ("ply", "PLY"),
        ("stl", "STL"),
        ("gltf", "glTF"),
        ("glb", "glTF"),
        ("fbx", "FBX"),
        ("3ds", "3DS"),
        ("dae", "COLLADA"),
        ("usd", "USD"),
        ("usda", "USD"),
        ("usdz", "USD"),
    ];
    BY_EXTENSION
        .iter()
        .find(|(extension, _)| has_extension(path, extension))
        .map(|(_, format)| *format)
}

/// The 3D format other than OBJ and RON that a file's first bytes say it is, whatever its name.
pub fn other_format_within(bytes: &[u8]) -> Option<&'static str> {
    let starts = |magic: &[u8]| bytes.starts_with(magic);
    if starts(b"ply\n") || starts(b"ply\r\n") {
        Some("PLY")
    } else if starts(b"glTF") {
        Some("glTF")
    } else if starts(b"Kaydara FBX Binary") {
        Some("FBX")
    } else if starts(b"solid ") && bytes.windows(6).take(1024).any(|w| w == b"facet ") {
        Some("STL")
    } else {
        None
    }
}

/// What phong says of a file in another 3D format.
pub fn refuse_other_format(path: &Path, format: &str) -> InputError {
    InputError::new(
        path,
        format!("phong reads Wavefront OBJ models and RON scenes; this is a {format} file"),
    )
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

/// The way the framing camera looks from the model's centre, with +y up: front right, above, as
/// product shots and F3D's default view do.
const VIEW_FROM: DVec3 = DVec3::new(0.55, 0.45, 1.0);

/// Which axis of a bare model points up (F3D's `--up`): scanners and CAD tools often write +z.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpAxis {
    PlusX,
    MinusX,
    #[default]
    PlusY,
    MinusY,
    PlusZ,
    MinusZ,
}

impl std::str::FromStr for UpAxis {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        Ok(match text.to_ascii_lowercase().as_str() {
            "+x" | "x" => Self::PlusX,
            "-x" => Self::MinusX,
            "+y" | "y" => Self::PlusY,
            "-y" => Self::MinusY,
            "+z" | "z" => Self::PlusZ,
            "-z" => Self::MinusZ,
            _ => return Err(format!("{text:?} is not an axis: +x, -x, +y, -y, +z or -z")),
        })
    }
}

impl UpAxis {
    /// The turn taking +y to this axis, which the camera and lights of a y-up model's scene are
    /// turned by. Each is a quarter or half turn, so the vectors stay exact; +z up looks from -y
    /// at the front, as Blender's front view does.
    fn rotation(self) -> DQuat {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            Self::PlusY => DQuat::IDENTITY,
            Self::MinusY => DQuat::from_rotation_x(PI),
            Self::PlusZ => DQuat::from_rotation_x(FRAC_PI_2),
            Self::MinusZ => DQuat::from_rotation_x(-FRAC_PI_2),
            Self::PlusX => DQuat::from_rotation_z(-FRAC_PI_2),
            Self::MinusX => DQuat::from_rotation_z(FRAC_PI_2),
        }
    }

    /// `v`, given with +y up, for this up: rounded, so a quarter turn of an axis is that axis.
    fn turn(self, v: DVec3) -> [f64; 3] {
        let turned = self.rotation() * v;
        let snap = |x: f64| if x.abs() < 1e-12 { 0.0 } else { x };
        [snap(turned.x), snap(turned.y), snap(turned.z)]
    }
}

/// Loads the model at `path` into the scene made for it, standing with `up` up.
pub(super) fn load(
    path: &Path,
    cache: &mut AssetCache,
    up: UpAxis,
) -> Result<LoadedScene, Problems> {
    cache.begin_load(path);
    let mut loaded = loader::load_model(description(path, up), path, cache)?;
    let meshes: Vec<_> = loaded
        .objects
        .iter()
        .flat_map(|o| &o.parts)
        .map(|part| part.mesh.clone())
        .collect();
    let points = meshes
        .iter()
        .flat_map(|mesh| &mesh.vertices)
        .map(|v| glam::Vec3::from(v.position).as_dvec3());
    if let Some(camera) = framing(points.clone(), up) {
        // near and far are f32, as the GPU's depth is: a model spanning near f32's own range
        // cannot be framed, and a camera it cannot validate would only fail later.
        if !(camera.near.is_finite() && camera.far.is_finite()) {
            let (lo, hi) = points.fold((f64::MAX, f64::MIN), |(lo, hi), p| {
                (lo.min(p.min_element()), hi.max(p.max_element()))
            });
            return Err(InputError::new(
                path,
                format!(
                    "the model spans {lo:.3e} to {hi:.3e}: too large for a camera to frame (its far plane passes the largest f32); scale it down"
                ),
            )
            .into());
        }
        loaded.desc.camera = camera;
    }
    Ok(loaded)
}

/// The lights of a model's scene, with +y up, each with why it is there.
fn lights() -> [(&'static str, LightDesc); 3] {
    [
        (
            "The key light, from above the camera's right shoulder.",
            LightDesc::Directional(DirectionalLightDesc {
                direction: [-0.5, -0.8, -0.6],
                ambient: [0.15; 3],
                diffuse: [0.7; 3],
                specular: [0.5; 3],
                shadows: false,
            }),
        ),
        (
            "The fill, from behind and below on the other side: no side is black as the view goes round.",
            LightDesc::Directional(DirectionalLightDesc {
                direction: [0.6, 0.3, 0.7],
                ambient: [0.0; 3],
                diffuse: [0.3; 3],
                specular: [0.0; 3],
                shadows: false,
            }),
        ),
        (
            "The headlight, from the eye: every face turned to the camera is lit (L in the viewer).",
            LightDesc::Headlight(HeadlightDesc::default()),
        ),
    ]
}

/// The lights of a model's scene standing with `up` up.
fn lights_standing(up: UpAxis) -> Vec<(&'static str, LightDesc)> {
    lights()
        .into_iter()
        .map(|(why, mut light)| {
            if let LightDesc::Directional(d) = &mut light {
                d.direction = up.turn(d.direction.into());
            }
            (why, light)
        })
        .collect()
}

/// The scene for a model, its camera still to be fitted to the model's bounds.
fn description(path: &Path, up: UpAxis) -> SceneDesc {
    let file_name = path.file_name().map_or_else(PathBuf::new, PathBuf::from);
    SceneDesc {
        camera: framing(box_corners(DVec3::splat(-1.0), DVec3::splat(1.0)), up)
            .expect("a cube can be framed"),
        background: DEFAULT_BACKGROUND,
        // MTL colours are sRGB values, as Blender and three.js read them.
        color: ColorMode::Srgb,
        shading: Default::default(),
        lights: lights_standing(up)
            .into_iter()
            .map(|(_, light)| light)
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
/// `obj` is written as a RON string, escaped, so any name comes back as it was.
pub fn scene_ron(scene: &SceneDesc, obj: &str) -> String {
    let position = |v: [f64; 3]| format!("({:?}, {:?}, {:?})", v[0], v[1], v[2]);
    let colour = |v: [f32; 3]| format!("({:?}, {:?}, {:?})", v[0], v[1], v[2]);
    let camera = &scene.camera;
    let lights: String = lights()
        .iter()
        .zip(&scene.lights)
        .map(|((why, _), light)| {
            let written = match light {
                LightDesc::Directional(d) => format!(
                    "Directional(direction: {}, ambient: {}, diffuse: {}, specular: {})",
                    position(d.direction),
                    colour(d.ambient),
                    colour(d.diffuse),
                    colour(d.specular)
                ),
                LightDesc::Headlight(h) => format!(
                    "Headlight(ambient: {}, diffuse: {}, specular: {})",
                    colour(h.ambient),
                    colour(h.diffuse),
                    colour(h.specular)
                ),
                other => unreachable!("a model's scene has no {other:?}"),
            };
            format!("        // {why}\n        {written},\n")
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
            obj: {obj},
            groups: {groups:?}, // how `g` lines name parts: Auto, Standard or Closing
            // Faces without normals in the file are smoothed, split where they meet at more
            // than this many degrees; File keeps them flat.
            normals: {normals:?},
            // material: Preset(\"gold\"), // one preset for every part; by default the MTL's
        ),
    ],
)
",
        // A comment ends at a line break: the name in it is made visible, with none left.
        name = crate::core::terminal::visible(obj.rsplit(['/', '\\']).next().unwrap_or(obj)),
        eye = position(camera.eye),
        target = position(camera.target),
        up = position(camera.up),
        fov = camera.fov_y,
        near = camera.near,
        far = camera.far,
        background = colour(scene.background),
        color = scene.color,
        shading = scene.shading,
        obj = ron::to_string(obj).expect("a string is always written"),
        groups = object.groups,
        normals = object.normals,
    )
}

/// A camera seeing every one of `points` (a model's vertices) from the front right and above
/// (for `up`): their projection fitted to a square within the vertical field of view, so any
/// landscape window shows all of it, and near and far holding them with room to zoom. `None`
/// without a finite point.
pub fn framing<P>(points: P, up: UpAxis) -> Option<CameraDesc>
where
    P: IntoIterator<Item = DVec3> + Clone,
{
    let up_vector = DVec3::from(up.turn(DVec3::Y));
    let from = DVec3::from(up.turn(VIEW_FROM)).normalize();
    let view = Framing {
        forward: -from,
        up: up_vector,
        tan_half_fov_y: (f64::from(FOV_Y).to_radians() * 0.5).tan(),
        aspect: 1.0,
    };
    let (target, distance) = view.fit(points.clone())?;
    let eye = target + from * distance;
    let (nearest, farthest) = points
        .into_iter()
        .filter(|p| p.is_finite())
        .map(|p| (p - eye).dot(-from))
        .fold((f64::INFINITY, 0.0f64), |(near, far), depth| {
            (near.min(depth), far.max(depth))
        });
    Some(CameraDesc {
        eye: eye.into(),
        target: target.into(),
        up: up_vector.into(),
        fov_y: FOV_Y,
        near: (nearest * 0.5).max(distance * 1e-4) as f32,
        far: (farthest * 4.0).max(distance * 2.0) as f32,
        animations: Vec::new(),
        target_animations: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::camera::FRAMED_SHARE;

    #[test]
    fn the_framing_camera_fits_the_box_to_the_view_between_near_and_far_on_every_up_axis() {
        let ups = [
            UpAxis::PlusX,
            UpAxis::MinusX,
            UpAxis::PlusY,
            UpAxis::MinusY,
            UpAxis::PlusZ,
            UpAxis::MinusZ,
        ];
        for up in ups {
            for (lo, hi) in [
                (DVec3::splat(-1.0), DVec3::splat(1.0)),
                (
                    DVec3::new(1e6, 2e6, 0.0),
                    DVec3::new(1e6 + 1e-3, 2e6 + 5e-4, 1e-3),
                ),
                (DVec3::new(-0.1, 0.0, -0.1), DVec3::new(0.1, 0.0, 0.1)),
                // Long and thin: a sphere fit would leave it small.
                (DVec3::new(-5.0, -0.2, -0.2), DVec3::new(5.0, 0.2, 0.2)),
            ] {
                let camera = framing(box_corners(lo, hi), up).unwrap();
                let eye = DVec3::from(camera.eye);
                let target = DVec3::from(camera.target);
                let camera_up = DVec3::from(camera.up);
                assert_eq!(camera_up, DVec3::from(up.turn(DVec3::Y)));
                let forward = (target - eye).normalize();
                let right = forward.cross(camera_up).normalize();
                let screen_up = right.cross(forward);
                // Above the model: the eye is on the up side of its centre.
                assert!(
                    (eye - target).dot(camera_up) > 0.0,
                    "{up:?}: seen from below"
                );
                let tan_half_fov = (f64::from(camera.fov_y).to_radians() * 0.5).tan();
                let mut widest: f64 = 0.0;
                for corner in box_corners(lo, hi) {
                    let to_corner = corner - eye;
                    let depth = to_corner.dot(forward);
                    assert!(
                        depth > f64::from(camera.near) && depth < f64::from(camera.far),
                        "{up:?} {corner} at depth {depth} outside {}..{}",
                        camera.near,
                        camera.far
                    );
                    let reach = (to_corner
                        .dot(right)
                        .abs()
                        .max(to_corner.dot(screen_up).abs())
                        / depth)
                        / tan_half_fov;
                    assert!(
                        reach <= FRAMED_SHARE + 1e-6,
                        "{up:?} {corner} reaches {reach}"
                    );
                    widest = widest.max(reach);
                }
                // Not cautious: the box touches the margin.
                assert!(
                    (widest - FRAMED_SHARE).abs() < 1e-6,
                    "{up:?} {lo}..{hi}: reaches only {widest}"
                );
            }
        }
    }

    #[test]
    fn up_axes_are_read_as_f3d_writes_them() {
        assert_eq!("+Z".parse(), Ok(UpAxis::PlusZ));
        assert_eq!("-x".parse(), Ok(UpAxis::MinusX));
        assert_eq!("y".parse(), Ok(UpAxis::PlusY));
        assert!(
            "up".parse::<UpAxis>()
                .unwrap_err()
                .contains("+x, -x, +y, -y, +z or -z")
        );
        assert_eq!(UpAxis::PlusZ.turn(DVec3::Y), [0.0, 0.0, 1.0]);
        assert_eq!(UpAxis::MinusX.turn(DVec3::Y), [-1.0, 0.0, 0.0]);
    }
}
