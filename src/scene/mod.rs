//! The scene file format: plain serde types for RON, parsing with file:line:col errors, and the
//! checks a description must pass before anything is loaded from it.
//!
//! Owns what a scene *says*, as text in and a description out: it opens no file (reading the
//! scene and the OBJ, MTL and image files it names is `assets`' job), and knows nothing of the
//! World or of wgpu. The format is documented in `docs/scene-format.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3, Quat};
use serde::Deserialize;

mod validate;

use crate::core::animation::Animation;
use crate::core::color::ColorMode;
use crate::core::error::{InputError, Problems};
use crate::core::transform::Transform;
pub use validate::{validate, warnings};

pub use crate::core::lighting::{MAX_LIGHTS, Shading};

pub type Rgb = [f32; 3];
/// Positions and directions: f64, so a scene far from the origin keeps its precision.
pub type Vec3Desc = [f64; 3];

/// A whole scene file: `Scene(camera: (..), lights: [..], objects: [..])`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename = "Scene", deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    #[serde(default = "default_background")]
    pub background: Rgb,
    #[serde(default)]
    pub color: ColorMode,
    /// The specular model every light uses.
    #[serde(default)]
    pub shading: Shading,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CameraDesc {
    pub eye: Vec3Desc,
    pub target: Vec3Desc,
    #[serde(default = "default_up")]
    pub up: Vec3Desc,
    /// Vertical field of view in degrees.
    #[serde(default = "default_fov")]
    pub fov_y: f32,
    #[serde(default = "default_near")]
    pub near: f32,
    #[serde(default = "default_far")]
    pub far: f32,
    /// Applied in order to a pose standing at `eye`, as an object's animations are to its
    /// transform: the eye goes where the pose's translation goes. `Spin(axis: (0, 1, 0),
    /// period: 8, pivot: target − eye)` is a turntable.
    #[serde(default)]
    pub animations: Vec<Animation>,
    /// The same for the point the camera looks at.
    #[serde(default)]
    pub target_animations: Vec<Animation>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum LightDesc {
    Point(PointLightDesc),
    Directional(DirectionalLightDesc),
    Spot(SpotLightDesc),
    Headlight(HeadlightDesc),
}

/// A light at the eye: a directional light shining the way the camera looks, which follows the
/// camera as it moves, so every face turned to the viewer is lit (F3D's and MeshLab's
/// headlight). What a bare model opens with beside its key and fill; the viewer's L key turns it
/// off and on. It casts no shadows and has no marker.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HeadlightDesc {
    #[serde(default)]
    pub ambient: Rgb,
    #[serde(default = "default_headlight_diffuse")]
    pub diffuse: Rgb,
    #[serde(default)]
    pub specular: Rgb,
}

impl Default for HeadlightDesc {
    fn default() -> Self {
        Self {
            ambient: [0.0; 3],
            diffuse: default_headlight_diffuse(),
            specular: [0.0; 3],
        }
    }
}

fn default_headlight_diffuse() -> Rgb {
    [0.3; 3]
}

/// A point light that shines into a cone: full inside `inner_degrees` of its direction, fading
/// smoothly to nothing at `outer_degrees` (LearnOpenGL's soft edge). Its ambient term lights
/// everywhere, as a point light's does.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SpotLightDesc {
    pub position: Vec3Desc,
    /// The way the cone points, from the light into the scene.
    pub direction: Vec3Desc,
    /// Half the angle of the fully lit cone, in degrees.
    #[serde(default = "default_inner_degrees")]
    pub inner_degrees: f32,
    /// Half the angle of the cone's outer edge, where the light ends.
    #[serde(default = "default_outer_degrees")]
    pub outer_degrees: f32,
    #[serde(default = "default_light_ambient")]
    pub ambient: Rgb,
    #[serde(default = "default_light_diffuse")]
    pub diffuse: Rgb,
    #[serde(default = "default_light_specular")]
    pub specular: Rgb,
    #[serde(default)]
    pub attenuation: Option<[f32; 3]>,
    #[serde(default = "default_true")]
    pub marker: bool,
    /// Parts between the light and a surface shadow it (a shadow map over the cone).
    #[serde(default)]
    pub shadows: bool,
    /// Applied in order to the light's position; the direction stays.
    #[serde(default)]
    pub animations: Vec<Animation>,
}

/// The three Phong intensities of a light.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PointLightDesc {
    pub position: Vec3Desc,
    #[serde(default = "default_light_ambient")]
    pub ambient: Rgb,
    #[serde(default = "default_light_diffuse")]
    pub diffuse: Rgb,
    #[serde(default = "default_light_specular")]
    pub specular: Rgb,
    /// Constant, linear and quadratic terms: intensity / (c + l·d + q·d²). None: no falloff,
    /// as in the original program.
    #[serde(default)]
    pub attenuation: Option<[f32; 3]>,
    /// Draw a small unlit cube where the light is.
    #[serde(default = "default_true")]
    pub marker: bool,
    /// Parts between the light and a surface shadow it (a cube of shadow maps).
    #[serde(default)]
    pub shadows: bool,
    /// Applied in order to the light's position.
    #[serde(default)]
    pub animations: Vec<Animation>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DirectionalLightDesc {
    /// The direction the light travels, from the light into the scene.
    pub direction: Vec3Desc,
    #[serde(default = "default_light_ambient")]
    pub ambient: Rgb,
    #[serde(default = "default_light_diffuse")]
    pub diffuse: Rgb,
    #[serde(default = "default_light_specular")]
    pub specular: Rgb,
    /// Parts between the light and a surface shadow it (a shadow map over the scene's bounds).
    #[serde(default)]
    pub shadows: bool,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// Shown by `inspect`; defaults to the OBJ file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// The OBJ file, relative to the scene file.
    pub obj: PathBuf,
    /// How the OBJ's `g` lines name its parts.
    #[serde(default)]
    pub groups: Groups,
    /// Where the faces' normals come from.
    #[serde(default)]
    pub normals: Normals,
    #[serde(default)]
    pub transform: TransformDesc,
    /// A material for every part of the object.
    #[serde(default)]
    pub material: Option<MaterialDesc>,
    /// Materials for single parts, by part name; these win over `material`.
    #[serde(default)]
    pub parts: BTreeMap<String, MaterialDesc>,
    /// Applied in order to the whole object's transform.
    #[serde(default)]
    pub animations: Vec<Animation>,
    /// Applied to single parts, by part name, after the object's own.
    #[serde(default)]
    pub part_animations: BTreeMap<String, Vec<Animation>>,
}

impl ObjectDesc {
    /// The name `inspect` and every message about the object show: `name`, else the OBJ file's
    /// stem.
    pub fn display_name(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            self.obj
                .file_stem()
                .map_or_else(|| "object".into(), |s| s.to_string_lossy().into_owned())
        })
    }
}

/// How an OBJ file's `g` lines name its parts (the rules are in `assets::obj`'s naming).
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq, Hash)]
pub enum Groups {
    /// Standard, unless the file carries the closing convention's sign: a `g` right after faces
    /// that gets no faces of its own. `inspect` says which was used.
    #[default]
    Auto,
    /// `g NAME` opens a group for the faces after it, as tobj, tinyobjloader and Blender read it.
    Standard,
    /// `g NAME` names the faces read before it, as the original program read it (and McGuire's
    /// material-named groups).
    Closing,
}

/// Where the normals of an object's faces come from.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq)]
pub enum Normals {
    /// The file's `vn` where a face names them; other faces are flat, lit by their own normal,
    /// as the original program drew every face.
    #[default]
    File,
    /// Every face flat, whatever the file says.
    Flat,
    /// The file's `vn` where given; other faces smooth: angle-weighted vertex normals, split
    /// where faces meet at more than this many degrees and between the file's `s` smoothing
    /// groups (`s off` faces stay flat).
    Smooth(f32),
}

// Validation refuses a NaN crease angle, so equality is reflexive; the cache keys parsed OBJs by
// how they were read.
impl Eq for Normals {}

impl std::hash::Hash for Normals {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        std::mem::discriminant(self).hash(state);
        if let Self::Smooth(crease) = self {
            // -0 equals 0, so it must hash as 0 does: adding 0 turns the one into the other.
            (crease + 0.0).to_bits().hash(state);
        }
    }
}

/// Composed as the original program did with glm: translate · rotate · scale.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    #[serde(default)]
    pub translate: Vec3Desc,
    #[serde(default)]
    pub rotate: Option<RotationDesc>,
    /// A number scales every axis alike; a triple scales each.
    #[serde(default = "default_scale", deserialize_with = "uniform_or_per_axis")]
    pub scale: Vec3Desc,
}

impl Default for TransformDesc {
    fn default() -> Self {
        Self {
            translate: [0.0; 3],
            rotate: None,
            scale: default_scale(),
        }
    }
}

impl TransformDesc {
    /// The transform the description gives; a zero rotation axis, which validation refuses,
    /// turns nothing.
    pub fn transform(&self) -> Transform {
        let rotation = self
            .rotate
            .as_ref()
            .and_then(|r| {
                DVec3::from(r.axis)
                    .try_normalize()
                    .map(|axis| (axis, f64::from(r.degrees)))
            })
            .map_or(Quat::IDENTITY, |(axis, degrees)| {
                DQuat::from_axis_angle(axis, degrees.to_radians()).as_quat()
            });
        Transform {
            translation: self.translate.into(),
            rotation,
            scale: DVec3::from(self.scale).as_vec3(),
        }
    }
}

/// `scale: 0.5` or `scale: (1, 2, 1)`.
fn uniform_or_per_axis<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec3Desc, D::Error> {
    struct ScaleVisitor;
    impl<'de> serde::de::Visitor<'de> for ScaleVisitor {
        type Value = Vec3Desc;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("a number (one scale for every axis) or a triple (x, y, z)")
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Vec3Desc, E> {
            Ok([v; 3])
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Vec3Desc, E> {
            Ok([v as f64; 3])
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Vec3Desc, E> {
            Ok([v as f64; 3])
        }
        fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<Vec3Desc, A::Error> {
            let mut axes = [0.0; 3];
            for (i, axis) in axes.iter_mut().enumerate() {
                *axis = seq
                    .next_element()?
                    .ok_or_else(|| serde::de::Error::invalid_length(i, &self))?;
            }
            if seq.next_element::<f64>()?.is_some() {
                return Err(serde::de::Error::invalid_length(4, &self));
            }
            Ok(axes)
        }
    }
    d.deserialize_any(ScaleVisitor)
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RotationDesc {
    pub axis: Vec3Desc,
    pub degrees: f32,
}

/// Where a part's material comes from.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum MaterialDesc {
    /// The OBJ file's own choice: its `material PRESET` line if it has one, else its MTL
    /// material.
    Mtl,
    /// One of the 24 presets (`phong materials` lists them).
    Preset(String),
    /// Boxed: a scene of a million objects holds a million descriptions, most of them a preset.
    Inline(Box<InlineMaterial>),
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InlineMaterial {
    #[serde(default)]
    pub ambient: Rgb,
    #[serde(default)]
    pub diffuse: Rgb,
    #[serde(default)]
    pub specular: Rgb,
    #[serde(default = "default_shininess")]
    pub shininess: f32,
    #[serde(default)]
    pub emission: Rgb,
    /// A diffuse texture, relative to the scene file.
    #[serde(default)]
    pub texture: Option<PathBuf>,
    /// An image multiplying the specular colour (its values read as strengths, never sRGB).
    #[serde(default)]
    pub specular_texture: Option<PathBuf>,
    /// An image multiplying the emission.
    #[serde(default)]
    pub emission_texture: Option<PathBuf>,
    /// How much of what is behind the surface it hides, 0..=1: below 1 it is blended over it.
    #[serde(default = "default_opacity")]
    pub opacity: f32,
    /// A mask cutting the surface out where it is below one half (its alpha channel where it
    /// has one, else its grey level), as MTL's `map_d`.
    #[serde(default)]
    pub alpha_texture: Option<PathBuf>,
    /// A tangent-space normal map (as MTL's `norm`): turns the shading normal where the part
    /// has texture coordinates.
    #[serde(default)]
    pub normal_texture: Option<PathBuf>,
}

/// The original program's clear colour.
pub const DEFAULT_BACKGROUND: Rgb = [0.05; 3];

fn default_opacity() -> f32 {
    1.0
}
fn default_background() -> Rgb {
    DEFAULT_BACKGROUND
}
fn default_up() -> Vec3Desc {
    [0.0, 1.0, 0.0]
}
fn default_fov() -> f32 {
    45.0
}
fn default_near() -> f32 {
    0.1
}
fn default_far() -> f32 {
    100.0
}
fn default_light_ambient() -> Rgb {
    [0.1; 3]
}
fn default_light_diffuse() -> Rgb {
    [0.5; 3]
}
fn default_light_specular() -> Rgb {
    [1.0; 3]
}
fn default_inner_degrees() -> f32 {
    20.0
}
fn default_outer_degrees() -> f32 {
    30.0
}
fn default_true() -> bool {
    true
}
fn default_scale() -> Vec3Desc {
    [1.0; 3]
}
fn default_shininess() -> f32 {
    32.0
}
/// Parses and validates scene text; `path` names the file in errors.
pub fn parse_scene_desc(text: &str, path: &Path) -> Result<SceneDesc, Problems> {
    let desc = parse_scene_syntax(text, path)?;
    let problems = validation_errors(&desc, path);
    if problems.is_empty() {
        Ok(desc)
    } else {
        Err(problems.into())
    }
}

/// What [`validate`] finds wrong with `desc`, as errors naming the scene file at `path`.
pub fn validation_errors(desc: &SceneDesc, path: &Path) -> Vec<InputError> {
    validate(desc)
        .into_iter()
        .map(|message| InputError::new(path, message))
        .collect()
}

/// Parses scene text into its description, checking its RON and types but not its values
/// (see [`validate`]); `path` names the file in errors.
pub fn parse_scene_syntax(text: &str, path: &Path) -> Result<SceneDesc, Problems> {
    if text.trim().is_empty() {
        return Err(InputError::new(
            path,
            "the scene file is empty: it needs at least Scene(camera: (eye: (..), target: (..)))",
        )
        .into());
    }
    let options = ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    );
    options.from_str(text).map_err(|e| {
        InputError {
            path: path.to_path_buf(),
            line: Some(e.span.start.line),
            column: Some(e.span.start.col),
            message: e.code.to_string(),
        }
        .into()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "(camera: (eye: (0, 0, 3), target: (0, 0, 0)))";

    #[test]
    fn defaults_fill_what_a_minimal_scene_leaves_out() {
        let desc = parse_scene_desc(MINIMAL, Path::new("s.ron")).unwrap();
        assert_eq!(desc.camera.fov_y, 45.0);
        assert_eq!(desc.camera.up, [0.0, 1.0, 0.0]);
        assert_eq!(desc.background, [0.05; 3]);
        assert_eq!(desc.color, ColorMode::Direct);
        assert!(desc.lights.is_empty() && desc.objects.is_empty());
    }

    #[test]
    fn unknown_fields_and_wrong_types_name_line_and_column() {
        let unknown = "(\n  camera: (eye: (0, 0, 3), target: (0, 0, 0)),\n  colour: Direct,\n)";
        let err = parse_scene_desc(unknown, Path::new("s.ron")).unwrap_err();
        let text = err.to_string();
        assert!(text.starts_with("s.ron:3:"), "{text}");
        assert!(text.contains(": error: "), "{text}");
        assert!(text.contains("colour"), "{text}");

        let wrong_type = "(camera: (eye: (0, 0, 3), target: (0, 0, 0), fov_y: \"wide\"))";
        let err = parse_scene_desc(wrong_type, Path::new("s.ron")).unwrap_err();
        assert_eq!(err.errors[0].line, Some(1));
        assert!(err.errors[0].column.unwrap() > 40, "{err}");
    }

    #[test]
    fn nan_and_impossible_values_are_refused_with_the_field_named() {
        let text = "(camera: (eye: (0, 0, 3), target: (0, 0, 3), fov_y: 180, near: 0),
            lights: [Point(position: (NaN, 0, 0))],
            objects: [(obj: \"a.obj\", transform: (rotate: (axis: (0, 0, 0), degrees: 90)))])";
        let err = parse_scene_desc(text, Path::new("s.ron")).unwrap_err();
        let text = err.to_string();
        for expected in [
            "camera.eye equals camera.target",
            "camera.fov_y 180",
            "camera.near 0 must be positive",
            "lights[0].position [NaN, 0.0, 0.0] is not finite",
            "objects[0] (a) transform.rotate.axis is zero",
        ] {
            assert!(text.contains(expected), "missing {expected:?} in\n{text}");
        }
    }

    /// Up is judged against the view's direction, whatever its length: an eye 1e300 from its
    /// target has one, and only an up along it, or none, is refused; a difference beyond an f64
    /// is refused as that.
    #[test]
    fn the_camera_up_is_judged_by_direction_at_any_distance() {
        let camera = |eye: &str, target: &str, up: &str| {
            let text = format!("(camera: (eye: {eye}, target: {target}, up: {up}))");
            parse_scene_desc(&text, Path::new("s.ron")).map_err(|e| e.to_string())
        };
        assert!(camera("(1e300, 1, 3)", "(-1e300, 0, 0)", "(0, 1, 0)").is_ok());
        assert!(camera("(0, 0, 3)", "(0, 0, 0)", "(0, 1e-300, 0)").is_ok());
        for (eye, target, up, said) in [
            (
                "(1e300, 0, 0)",
                "(-1e300, 0, 0)",
                "(1, 0, 0)",
                "camera.up is zero or parallel",
            ),
            (
                "(0, 0, 3)",
                "(0, 0, 0)",
                "(0, 0, 0)",
                "camera.up is zero or parallel",
            ),
            (
                "(1e308, 0, 0)",
                "(-1e308, 0, 0)",
                "(0, 1, 0)",
                "are too far apart",
            ),
        ] {
            let err = camera(eye, target, up).unwrap_err();
            assert!(err.contains(said), "{eye} {target} {up}: {err}");
            assert_eq!(err.lines().count(), 1, "{err}");
        }
    }

    #[test]
    fn more_lights_than_the_shader_holds_is_an_error_naming_the_limit() {
        let lights = vec!["Point(position: (0, 1, 0))"; MAX_LIGHTS + 1].join(", ");
        let text = format!("(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [{lights}])");
        let err = parse_scene_desc(&text, Path::new("s.ron")).unwrap_err();
        assert!(err.to_string().contains("17 lights; at most 16"), "{err}");
    }
}
