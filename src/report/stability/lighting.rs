//! Cases of the lighting terms at their edges: shininess 0 and 1e6, lights on a surface, inside
//! an object and at the camera, of zero and of huge intensity, and more lights than the shader
//! holds.

use glam::Vec3;

use super::Case;
use super::probe::{
    CAMERA, CUBE, LIGHT, QUAD, ensure, matches_reference, object, probe, refused, scene,
};

pub(super) fn shininess_zero() -> Case {
    Case {
        name: "shininess 0 (pow(0, 0))",
        handling: "the shader and the reference take pow(x, 0) as 1 for every x, 0 included: the whole quad gets the full specular term",
        run: |gpu| {
            let objects = "(obj: \"q.obj\", material: Inline(diffuse: (0.5, 0.5, 0.5), specular: (0.5, 0.5, 0.5), shininess: 0))";
            let mut probe = probe(
                gpu,
                &[("q.obj", QUAD)],
                &scene(CAMERA, LIGHT, objects),
                (64, 64),
                0.0,
            )?;
            // Ls · Ks = 1 · 0.5 everywhere on the quad, whatever R·V is.
            let quad: Vec<&[f32; 4]> = probe.pixels.iter().filter(|p| p[0] > 0.0).collect();
            let least = quad
                .iter()
                .map(|p| p[0].min(p[1]).min(p[2]))
                .fold(f32::MAX, f32::min);
            ensure(!quad.is_empty() && least >= 0.5 - 1e-6, || {
                format!("a quad pixel is {least}, below the specular term 0.5")
            })?;
            Ok(format!(
                "every one of {} quad pixels at least 0.5; {}",
                quad.len(),
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn shininess_huge() -> Case {
    Case {
        name: "shininess 1e6",
        handling: "pow of a base below 1 underflows to 0 and of 1 stays 1: a pin-point highlight, finite",
        run: |gpu| {
            let objects = "(obj: \"q.obj\", material: Inline(diffuse: (0.5, 0.5, 0.5), specular: (1, 1, 1), shininess: 1e6))";
            let mut probe = probe(
                gpu,
                &[("q.obj", QUAD)],
                &scene(CAMERA, LIGHT, objects),
                (64, 64),
                0.0,
            )?;
            // Without the highlight a pixel is at most Ld · Kd = 0.25.
            let highlighted = probe.pixels.iter().filter(|p| p[0] > 0.25 + 1e-6).count();
            ensure(highlighted <= 4, || {
                format!("{highlighted} pixels in the highlight")
            })?;
            Ok(format!(
                "{highlighted} pixels in the highlight; {}",
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn light_on_a_surface() -> Case {
    Case {
        name: "light exactly on a surface",
        handling: "the direction to the light is normalized with a fallback (the normal): such points are fully lit rather than NaN",
        run: |gpu| {
            matches_reference(
                gpu,
                &[("q.obj", QUAD)],
                &scene(
                    CAMERA,
                    "Point(position: (0, 0, 0), marker: false)",
                    &object("q.obj", ""),
                ),
                (64, 64),
            )
        },
    }
}

pub(super) fn light_inside_an_object() -> Case {
    Case {
        name: "light inside an object",
        handling: "no shadows: faces lit from behind get no diffuse term (N·L < 0); the original program's Phong does not gate the specular term by N·L, so where R·V > 0 a faint highlight remains, as in its shader",
        run: |gpu| {
            let mut probe = probe(
                gpu,
                &[("c.obj", CUBE)],
                &scene(
                    "eye: (3, 2, 4), target: (0, 0, 0)",
                    "Point(position: (0, 0, 0), marker: false)",
                    &object("c.obj", ""),
                ),
                (64, 64),
                0.0,
            )?;
            let pearl = crate::core::material::preset("pearl").map_err(|e| e.to_string())?;
            // The light's default ambient is 0.1. Pearl's specular is grey and its diffuse is
            // not: beyond the ambient, a pixel may hold only a grey highlight.
            let ambient = pearl.ambient * 0.1;
            let cube: Vec<[f32; 4]> = probe
                .pixels
                .iter()
                .copied()
                .filter(|p| p[0] > 0.0)
                .collect();
            for p in &cube {
                let beyond = Vec3::new(p[0], p[1], p[2]) - ambient;
                let grey = beyond.max_element() - beyond.min_element() < 1e-6;
                ensure(grey && beyond.min_element() > -1e-6, || {
                    format!(
                        "a cube pixel is {p:?}: not the ambient {ambient} plus a grey highlight"
                    )
                })?;
            }
            ensure(!cube.is_empty(), || "the cube is not seen".into())?;
            Ok(format!(
                "all {} cube pixels La·Ka and no diffuse; {}",
                cube.len(),
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn light_at_the_camera() -> Case {
    Case {
        name: "light at the camera",
        handling: "nothing special: L equals V, and the marker cube (drawn around the eye) is hidden by the near plane",
        run: |gpu| {
            matches_reference(
                gpu,
                &[("q.obj", QUAD)],
                &scene(CAMERA, "Point(position: (0, 0, 4))", &object("q.obj", "")),
                (64, 64),
            )
        },
    }
}

pub(super) fn zero_light_intensity() -> Case {
    Case {
        name: "zero light intensity",
        handling: "every term is 0: the surface is black (emission aside), which is the right answer",
        run: |gpu| {
            let light = "Point(position: (1, 1, 3), ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0), marker: false)";
            let objects = "(obj: \"q.obj\", material: Preset(\"pearl\")), (obj: \"q.obj\", transform: (translate: (0, 0, -1), scale: (3, 3, 1)), material: Inline(emission: (0.2, 0.2, 0.2)))";
            let mut probe = probe(
                gpu,
                &[("q.obj", QUAD)],
                &scene(CAMERA, light, objects),
                (64, 64),
                0.0,
            )?;
            // The pearl quad covers the centre, the emissive one the border around it.
            let (centre, border) = (probe.pixel(32, 32), probe.pixel(2, 2));
            ensure(centre == [0.0; 3] && border == [0.2; 3], || {
                format!("centre {centre:?} (0 wanted), border {border:?} (0.2 wanted)")
            })?;
            let only_those = probe
                .pixels
                .iter()
                .all(|p| p[..3] == [0.0; 3] || p[..3] == [0.2; 3]);
            ensure(only_those, || {
                "a pixel is neither 0 nor the emission".into()
            })?;
            Ok(format!(
                "the lit quad exactly 0, the emissive one 0.2; {}",
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn huge_light_intensity() -> Case {
    Case {
        name: "huge light intensity (1e6)",
        handling: "f32 arithmetic has headroom to 3e38; an 8-bit target clamps to white, a float target keeps the value",
        run: |gpu| {
            let light = "Point(position: (1, 1, 3), ambient: (1e6, 1e6, 1e6), diffuse: (1e6, 1e6, 1e6), specular: (1e6, 1e6, 1e6), marker: false)";
            let mut probe = probe(
                gpu,
                &[("q.obj", QUAD)],
                &scene(CAMERA, light, &object("q.obj", "")),
                (64, 64),
                0.0,
            )?;
            ensure(probe.max_value() > 1e5, || {
                format!("the brightest value is {:.3e}, not kept", probe.max_value())
            })?;
            Ok(format!(
                "{}; {}",
                probe.summary(),
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn ten_thousand_lights() -> Case {
    Case {
        name: "10,000 lights",
        handling: "refused, naming the limit: the shader's light array holds 16",
        run: |gpu| {
            let lights = vec!["Point(position: (0, 1, 0))"; 10_000].join(", ");
            refused(
                gpu,
                &[],
                &format!("Scene(camera: ({CAMERA}), lights: [{lights}])"),
                "10000 lights; at most 16",
            )
        },
    }
}
