//! The scene file format: plain serde types for RON, parsing with file:line:col errors, and the
//! checks a description must pass before anything is loaded from it.
//!
//! Owns what a scene *says*. It does not open OBJ, MTL or image files (that is `assets`), and it
//! knows nothing of the World or of wgpu. The format is documented in `docs/scene-format.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::animation::Animation;
use crate::error::{InputError, Problems};
use crate::source;

/// The most lights a scene may hold; the shader's light array has this many slots.
pub const MAX_LIGHTS: usize = 16;

pub type Rgb = [f32; 3];
pub type Vec3Desc = [f32; 3];

/// A whole scene file: `Scene(camera: (..), lights: [..], objects: [..])`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(rename = "Scene", deny_unknown_fields)]
pub struct SceneDesc {
    pub camera: CameraDesc,
    #[serde(default = "default_background")]
    pub background: Rgb,
    #[serde(default)]
    pub color: ColorMode,
    #[serde(default)]
    pub lights: Vec<LightDesc>,
    #[serde(default)]
    pub objects: Vec<ObjectDesc>,
}

/// How lit values become pixels.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum ColorMode {
    /// The original program's look: lit values written straight to an 8-bit target, textures
    /// used as stored, no gamma anywhere.
    #[default]
    Direct,
    /// Lighting in linear light: textures decoded from sRGB, the output encoded to sRGB.
    Srgb,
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
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum LightDesc {
    Point(PointLightDesc),
    Directional(DirectionalLightDesc),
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
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectDesc {
    /// Shown by `inspect`; defaults to the OBJ file's stem.
    #[serde(default)]
    pub name: Option<String>,
    /// The OBJ file, relative to the scene file.
    pub obj: PathBuf,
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

/// Composed as the original program did with glm: translate · rotate · scale.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TransformDesc {
    #[serde(default)]
    pub translate: Vec3Desc,
    #[serde(default)]
    pub rotate: Option<RotationDesc>,
    #[serde(default = "default_scale")]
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
    Inline(InlineMaterial),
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
}

/// The original program's clear colour.
pub const DEFAULT_BACKGROUND: Rgb = [0.05; 3];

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
fn default_true() -> bool {
    true
}
fn default_scale() -> Vec3Desc {
    [1.0; 3]
}
fn default_shininess() -> f32 {
    32.0
}

/// Reads, parses and validates a scene file.
pub fn load_scene_desc(path: &Path) -> Result<SceneDesc, Problems> {
    let text = source::read_text(path)
        .map_err(|e| InputError::new(path, format!("cannot read scene file: {e}")))?;
    parse_scene_desc(&text, path)
}

/// Parses and validates scene text; `path` names the file in errors.
pub fn parse_scene_desc(text: &str, path: &Path) -> Result<SceneDesc, Problems> {
    let options = ron::Options::default().with_default_extension(
        ron::extensions::Extensions::IMPLICIT_SOME
            | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
    );
    let desc: SceneDesc = options.from_str(text).map_err(|e| InputError {
        path: path.to_path_buf(),
        line: Some(e.span.start.line),
        column: Some(e.span.start.col),
        message: e.code.to_string(),
    })?;
    let problems = validate(&desc);
    if problems.is_empty() {
        Ok(desc)
    } else {
        Err(Problems(
            problems
                .into_iter()
                .map(|message| InputError::new(path, message))
                .collect(),
        ))
    }
}

/// Every reason the description cannot be drawn, each naming the field.
pub fn validate(desc: &SceneDesc) -> Vec<String> {
    let mut problems = Vec::new();
    let mut problems_of_animations = Vec::new();
    let mut check = |ok: bool, message: String| {
        if !ok {
            problems.push(message);
        }
    };
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    let non_negative = |v: &[f32]| v.iter().all(|x| x.is_finite() && *x >= 0.0);

    let camera = &desc.camera;
    for (field, value) in [
        ("eye", camera.eye),
        ("target", camera.target),
        ("up", camera.up),
    ] {
        check(
            finite(&value),
            format!("camera.{field} {value:?} is not finite"),
        );
    }
    check(
        camera.eye != camera.target,
        "camera.eye equals camera.target: the view has no direction".into(),
    );
    let forward = glam::Vec3::from(camera.target) - glam::Vec3::from(camera.eye);
    check(
        forward.cross(glam::Vec3::from(camera.up)).length_squared()
            > 1e-12 * forward.length_squared(),
        "camera.up is zero or parallel to the view direction".into(),
    );
    check(
        camera.fov_y > 0.0 && camera.fov_y < 180.0,
        format!(
            "camera.fov_y {} must lie strictly between 0 and 180 degrees",
            camera.fov_y
        ),
    );
    check(
        camera.near > 0.0 && camera.near.is_finite(),
        format!("camera.near {} must be positive", camera.near),
    );
    check(
        camera.far > camera.near && camera.far.is_finite(),
        format!(
            "camera.far {} must be finite and beyond near ({})",
            camera.far, camera.near
        ),
    );
    check(
        non_negative(&desc.background),
        format!(
            "background {:?} must be finite and non-negative",
            desc.background
        ),
    );
    check(
        desc.lights.len() <= MAX_LIGHTS,
        format!(
            "the scene has {} lights; at most {MAX_LIGHTS} are supported",
            desc.lights.len()
        ),
    );
    for (i, light) in desc.lights.iter().enumerate() {
        let (kind, colours) = match light {
            LightDesc::Point(p) => {
                check(
                    finite(&p.position),
                    format!("lights[{i}].position {:?} is not finite", p.position),
                );
                if let Some(attenuation) = p.attenuation {
                    check(
                        non_negative(&attenuation) && attenuation.iter().any(|x| *x > 0.0),
                        format!(
                            "lights[{i}].attenuation {attenuation:?} must be non-negative and not all zero"
                        ),
                    );
                }
                check_animations(
                    &mut problems_of_animations,
                    &format!("lights[{i}].animations"),
                    &p.animations,
                );
                ("point", [p.ambient, p.diffuse, p.specular])
            }
            LightDesc::Directional(d) => {
                check(
                    has_direction(d.direction),
                    format!(
                        "lights[{i}].direction {:?} must be finite and long enough to have a direction",
                        d.direction
                    ),
                );
                ("directional", [d.ambient, d.diffuse, d.specular])
            }
        };
        for (term, colour) in ["ambient", "diffuse", "specular"].iter().zip(colours) {
            check(
                non_negative(&colour),
                format!("lights[{i}] ({kind}) {term} {colour:?} must be finite and non-negative"),
            );
        }
    }
    for (i, object) in desc.objects.iter().enumerate() {
        let at = format!("objects[{i}] ({})", object.obj.display());
        let t = &object.transform;
        check(
            finite(&t.translate),
            format!("{at} transform.translate {:?} is not finite", t.translate),
        );
        check(
            finite(&t.scale),
            format!("{at} transform.scale {:?} is not finite", t.scale),
        );
        if let Some(rotation) = &t.rotate {
            check(
                finite(&rotation.axis) && rotation.degrees.is_finite(),
                format!("{at} transform.rotate {rotation:?} is not finite"),
            );
            check(
                has_direction(rotation.axis) || rotation.degrees == 0.0,
                format!(
                    "{at} transform.rotate.axis is zero (or too short to normalize): a rotation needs an axis"
                ),
            );
        }
        check_animations(
            &mut problems_of_animations,
            &format!("{at} animations"),
            &object.animations,
        );
        for (part, animations) in &object.part_animations {
            check_animations(
                &mut problems_of_animations,
                &format!("{at} part_animations[\"{part}\"]"),
                animations,
            );
        }
        let materials = object
            .material
            .iter()
            .map(|m| ("material".to_string(), m))
            .chain(
                object
                    .parts
                    .iter()
                    .map(|(part, m)| (format!("parts[\"{part}\"]"), m)),
            );
        for (field, material) in materials {
            if let MaterialDesc::Inline(m) = material {
                for (term, colour) in [
                    ("ambient", m.ambient),
                    ("diffuse", m.diffuse),
                    ("specular", m.specular),
                    ("emission", m.emission),
                ] {
                    check(
                        non_negative(&colour),
                        format!("{at} {field} {term} {colour:?} must be finite and non-negative"),
                    );
                }
                check(
                    m.shininess.is_finite() && m.shininess >= 0.0,
                    format!(
                        "{at} {field} shininess {} must be finite and non-negative",
                        m.shininess
                    ),
                );
            }
        }
    }
    problems.extend(problems_of_animations);
    problems
}

/// Whether normalizing in f32 gives a unit vector (1e-30 does not: its length squared
/// underflows).
fn has_direction(v: Vec3Desc) -> bool {
    glam::Vec3::from(v).try_normalize().is_some()
}

fn check_animations(problems: &mut Vec<String>, at: &str, animations: &[Animation]) {
    for (i, animation) in animations.iter().enumerate() {
        problems.extend(
            animation
                .validate()
                .into_iter()
                .map(|p| format!("{at}[{i}]: {p}")),
        );
    }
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
        assert!(text.starts_with("error: s.ron:3:"), "{text}");
        assert!(text.contains("colour"), "{text}");

        let wrong_type = "(camera: (eye: (0, 0, 3), target: (0, 0, 0), fov_y: \"wide\"))";
        let err = parse_scene_desc(wrong_type, Path::new("s.ron")).unwrap_err();
        assert_eq!(err.0[0].line, Some(1));
        assert!(err.0[0].column.unwrap() > 40, "{err}");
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
            "objects[0] (a.obj) transform.rotate.axis is zero",
        ] {
            assert!(text.contains(expected), "missing {expected:?} in\n{text}");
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
