//! The checks a description must pass before anything is loaded from it: every value finite
//! and in range, each problem naming its field.

use std::fmt;

use super::{
    CameraDesc, LightDesc, MAX_LIGHTS, MaterialDesc, Normals, ObjectDesc, SceneDesc, Vec3Desc,
};
use crate::core::animation::Animation;
use crate::core::transform::{DrawMatrices, unit_direction};

/// Every reason the description cannot be drawn, each naming the field: the scene's own
/// values first, then its animations'.
pub fn validate(desc: &SceneDesc) -> Vec<String> {
    let mut checks = Checks::default();
    check_camera(&mut checks, &desc.camera);
    checks.check(non_negative(&desc.background), || {
        format!(
            "background {:?} must be finite and non-negative",
            desc.background
        )
    });
    checks.check(desc.lights.len() <= MAX_LIGHTS, || {
        format!(
            "the scene has {} lights; at most {MAX_LIGHTS} are supported",
            desc.lights.len()
        )
    });
    for (i, light) in desc.lights.iter().enumerate() {
        check_light(&mut checks, i, light);
    }
    for (i, object) in desc.objects.iter().enumerate() {
        check_object(&mut checks, i, object);
    }
    checks.problems.extend(checks.of_animations);
    checks.problems
}

/// The problems found so far, those of animations kept apart to be told last.
#[derive(Default)]
struct Checks {
    problems: Vec<String>,
    of_animations: Vec<String>,
}

impl Checks {
    /// The message is only made for a failed check: a million objects pass theirs.
    fn check(&mut self, ok: bool, message: impl FnOnce() -> String) {
        if !ok {
            self.problems.push(message());
        }
    }

    fn animations(&mut self, at: impl fmt::Display, animations: &[Animation]) {
        for (i, animation) in animations.iter().enumerate() {
            self.of_animations.extend(
                animation
                    .validate()
                    .into_iter()
                    .map(|p| format!("{at}[{i}]: {p}")),
            );
        }
    }
}

fn check_camera(checks: &mut Checks, camera: &CameraDesc) {
    for (field, value) in [
        ("eye", camera.eye),
        ("target", camera.target),
        ("up", camera.up),
    ] {
        checks.check(finite(&value), || {
            format!("camera.{field} {value:?} is not finite")
        });
    }
    checks.check(camera.eye != camera.target, || {
        "camera.eye equals camera.target: the view has no direction".into()
    });
    let view = glam::DVec3::from(camera.target) - glam::DVec3::from(camera.eye);
    checks.check(
        view.is_finite() || !(finite(&camera.eye) && finite(&camera.target)),
        || {
            "camera.eye and camera.target are too far apart: their difference is beyond an f64"
                .into()
        },
    );
    // By direction, so an eye 1e300 from its target is judged by where it looks, not by a
    // length that overflows.
    let (forward, up) = (
        unit_direction(view),
        unit_direction(glam::DVec3::from(camera.up)),
    );
    // With no view direction, up cannot be judged against it: that is reported once, above.
    checks.check(
        camera.eye == camera.target
            || !view.is_finite()
            || forward.cross(up).length_squared()
                > 1e-12 * forward.length_squared() * up.length_squared(),
        || "camera.up is zero or parallel to the view direction".into(),
    );
    checks.check(camera.fov_y > 0.0 && camera.fov_y < 180.0, || {
        format!(
            "camera.fov_y {} must lie strictly between 0 and 180 degrees",
            camera.fov_y
        )
    });
    checks.check(camera.near > 0.0 && camera.near.is_finite(), || {
        format!("camera.near {} must be positive", camera.near)
    });
    checks.check(camera.far > camera.near && camera.far.is_finite(), || {
        format!(
            "camera.far {} must be finite and beyond near ({})",
            camera.far, camera.near
        )
    });
    checks.animations("camera.animations", &camera.animations);
    checks.animations("camera.target_animations", &camera.target_animations);
}

fn check_light(checks: &mut Checks, i: usize, light: &LightDesc) {
    let (kind, colours) = match light {
        LightDesc::Point(p) => {
            check_positioned_light(checks, i, p.position, p.attenuation);
            checks.animations(format_args!("lights[{i}].animations"), &p.animations);
            ("point", [p.ambient, p.diffuse, p.specular])
        }
        LightDesc::Spot(s) => {
            check_positioned_light(checks, i, s.position, s.attenuation);
            check_direction(checks, i, s.direction);
            checks.check(
                (0.0..=90.0).contains(&s.inner_degrees)
                    && (0.0..=90.0).contains(&s.outer_degrees)
                    && s.outer_degrees > 0.0
                    && s.inner_degrees <= s.outer_degrees,
                || format!(
                    "lights[{i}] (spot) cone inner_degrees {} and outer_degrees {}: each is a half angle of 0 to 90 degrees, the outer above 0 and at least the inner",
                    s.inner_degrees, s.outer_degrees
                ),
            );
            checks.animations(format_args!("lights[{i}].animations"), &s.animations);
            ("spot", [s.ambient, s.diffuse, s.specular])
        }
        LightDesc::Directional(d) => {
            check_direction(checks, i, d.direction);
            ("directional", [d.ambient, d.diffuse, d.specular])
        }
        LightDesc::Headlight(h) => ("headlight", [h.ambient, h.diffuse, h.specular]),
    };
    for (term, colour) in ["ambient", "diffuse", "specular"].iter().zip(colours) {
        checks.check(non_negative(&colour), || {
            format!("lights[{i}] ({kind}) {term} {colour:?} must be finite and non-negative")
        });
    }
}

/// What a light with a position can get wrong: the position, and the falloff.
fn check_positioned_light(
    checks: &mut Checks,
    i: usize,
    position: Vec3Desc,
    attenuation: Option<[f32; 3]>,
) {
    checks.check(finite(&position), || {
        format!("lights[{i}].position {position:?} is not finite")
    });
    if let Some(attenuation) = attenuation {
        checks.check(
            non_negative(&attenuation) && attenuation.iter().any(|x| *x > 0.0),
            || {
                format!(
                    "lights[{i}].attenuation {attenuation:?} must be non-negative and not all zero"
                )
            },
        );
    }
}

fn check_direction(checks: &mut Checks, i: usize, direction: Vec3Desc) {
    checks.check(has_direction(direction), || {
        format!(
            "lights[{i}].direction {direction:?} must be finite and long enough to have a direction"
        )
    });
}

fn check_object(checks: &mut Checks, i: usize, object: &ObjectDesc) {
    let at = ObjectAt(i, object);
    checks.check(!object.obj.as_os_str().is_empty(), || {
        format!("objects[{i}].obj is empty: name an OBJ file, relative to the scene file")
    });
    let t = &object.transform;
    checks.check(finite(&t.translate), || {
        format!("{at} transform.translate {:?} is not finite", t.translate)
    });
    checks.check(finite(&t.scale), || {
        format!("{at} transform.scale {:?} is not finite", t.scale)
    });
    if let Some(rotation) = &t.rotate {
        checks.check(
            finite(&rotation.axis) && rotation.degrees.is_finite(),
            || format!("{at} transform.rotate {rotation:?} is not finite"),
        );
        checks.check(
            has_direction(rotation.axis) || rotation.degrees == 0.0,
            || format!(
                "{at} transform.rotate.axis is zero (or too short to normalize): a rotation needs an axis"
            ),
        );
    }
    if let Normals::Smooth(crease) = object.normals {
        checks.check((0.0..=180.0).contains(&crease), || {
            format!("{at} normals Smooth({crease}): the crease angle must be 0 to 180 degrees")
        });
    }
    checks.animations(format_args!("{at} animations"), &object.animations);
    for (part, animations) in &object.part_animations {
        checks.animations(format_args!("{at} part_animations[\"{part}\"]"), animations);
    }
    let materials = object
        .material
        .iter()
        .map(|m| (None, m))
        .chain(object.parts.iter().map(|(part, m)| (Some(part), m)));
    for (part, material) in materials {
        let field = || part.map_or("material".into(), |part| format!("parts[\"{part}\"]"));
        if let MaterialDesc::Inline(m) = material {
            for (term, colour) in [
                ("ambient", m.ambient),
                ("diffuse", m.diffuse),
                ("specular", m.specular),
                ("emission", m.emission),
            ] {
                checks.check(non_negative(&colour), || {
                    format!(
                        "{at} {} {term} {colour:?} must be finite and non-negative",
                        field()
                    )
                });
            }
            checks.check(m.shininess.is_finite() && m.shininess >= 0.0, || {
                format!(
                    "{at} {} shininess {} must be finite and non-negative",
                    field(),
                    m.shininess
                )
            });
            checks.check((0.0..=1.0).contains(&m.opacity), || {
                format!(
                    "{at} {} opacity {} must be within 0..=1",
                    field(),
                    m.opacity
                )
            });
        }
    }
}

/// Where in the description an object's problem is, written out only for a problem.
struct ObjectAt<'a>(usize, &'a ObjectDesc);

impl fmt::Display for ObjectAt<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "objects[{}] ({})", self.0, self.1.display_name())
    }
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn non_negative(v: &[f32]) -> bool {
    v.iter().all(|x| x.is_finite() && *x >= 0.0)
}

/// Whether normalizing in f32, where directions are used, gives a unit vector (1e-30 does not:
/// its length squared underflows).
fn has_direction(v: Vec3Desc) -> bool {
    glam::DVec3::from(v).as_vec3().try_normalize().is_some()
}

/// What a valid description says that is probably not meant, each naming the field: the scene
/// draws, but not as its author expects.
pub fn warnings(desc: &SceneDesc) -> Vec<String> {
    let mut warnings = Vec::new();
    if desc.lights.is_empty() {
        warnings.push(
            "the scene has no lights: every part shows only its emission (add a Point or Directional light)"
                .to_string(),
        );
    }
    for (i, object) in desc.objects.iter().enumerate() {
        // Animated parts are told of when they are drawn, at the moment they cannot be.
        if object.animations.is_empty()
            && let Err(why) = DrawMatrices::of(&object.transform.transform())
        {
            let what = if object.part_animations.is_empty() {
                "the object is not drawn"
            } else {
                "its parts without part_animations are not drawn"
            };
            warnings.push(format!(
                "objects[{i}] ({}) transform: {why}; {what}",
                object.display_name()
            ));
        }
    }
    warnings
}
