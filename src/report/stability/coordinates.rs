//! Cases of extreme extents: coordinates of 1e7 and 1e-7, a scene 1e9 units from the origin, a
//! view 1000 times wider than high, a depth range from 1e-6 to 1e9, and shadows a millimetre and
//! ten kilometres across a million units out.

use super::Case;
use super::probe::{CAMERA, CUBE, LIGHT, QUAD, ensure, matches_reference, object, probe, scene};
use crate::ecs::components::Light;

pub(super) fn huge_coordinates() -> Case {
    Case {
        name: "huge coordinates (1e7) with the camera framed on them",
        handling: "positions are f64 up to the GPU, which sees them relative to the eye; the normal matrix is computed in f64 and rescaled; reversed-Z depth",
        run: |gpu| {
            let camera = "eye: (1e7, 1e7, 1.4e7), target: (1e7, 1e7, 1e7), near: 1e4, far: 1e8";
            let cube = object(
                "c.obj",
                "transform: (translate: (1e7, 1e7, 1e7), scale: (1e6, 1e6, 1e6))",
            );
            let light = "Point(position: (1.2e7, 1.2e7, 1.3e7), marker: false)";
            matches_reference(
                gpu,
                &[("c.obj", CUBE)],
                &scene(camera, light, &cube),
                (64, 64),
            )
        },
    }
}

pub(super) fn tiny_coordinates() -> Case {
    Case {
        name: "tiny coordinates (1e-7) with the camera framed on them",
        handling: "as for huge ones: only ratios matter to f32, and near may be as small as the scene needs",
        run: |gpu| {
            let camera = "eye: (0, 0, 4e-7), target: (0, 0, 0), near: 1e-8, far: 1e-5";
            let cube = object("c.obj", "transform: (scale: (1e-7, 1e-7, 1e-7))");
            let light = "Point(position: (1e-7, 1e-7, 3e-7), marker: false)";
            matches_reference(
                gpu,
                &[("c.obj", CUBE)],
                &scene(camera, light, &cube),
                (64, 64),
            )
        },
    }
}

pub(super) fn far_from_the_origin() -> Case {
    Case {
        name: "a small scene 1e5, 1e7 and 1e9 units from the origin",
        handling: "positions stay f64 until the shader takes the eye from them in high and low f32 parts: the cube renders as it does at the origin, to one level off its silhouette",
        run: |gpu| {
            let at = |o: f64| {
                let camera = format!("eye: ({}, 1.5, 4), target: ({o}, 0, 0)", o + 0.7);
                let light = format!("Point(position: ({}, 2, 3), marker: false)", o + 0.3);
                let cube = object("c.obj", &format!("transform: (translate: ({o}, 0, 0))"));
                scene(&camera, &light, &cube)
            };
            let mut origin = probe(gpu, &[("c.obj", CUBE)], &at(0.0), (64, 64), 0.0)?;
            let edges = origin.reference(2).edges;
            let mut worst = 0.0f32;
            for offset in [1e5, 1e7, 1e9] {
                let far = probe(gpu, &[("c.obj", CUBE)], &at(offset), (64, 64), 0.0)?;
                for (i, (a, b)) in origin.pixels.iter().zip(&far.pixels).enumerate() {
                    if !edges[i] {
                        worst = (0..3).fold(worst, |w, c| w.max((a[c] - b[c]).abs()));
                    }
                }
            }
            ensure(worst <= 1.0 / 255.0, || {
                format!(
                    "a pixel is {:.2} levels off its colour at the origin",
                    worst * 255.0
                )
            })?;
            Ok(format!(
                "at most {:.3} levels from the origin's render off silhouettes; origin {}",
                worst * 255.0,
                origin.against_reference()?
            ))
        },
    }
}

pub(super) fn extreme_aspect_ratio() -> Case {
    Case {
        name: "extreme aspect ratio (1000:1)",
        handling: "the projection takes any positive aspect; sizes are checked (1..=16384 a side)",
        // The quad is stretched to span the view, which is 1000 times wider than high.
        run: |gpu| {
            matches_reference(
                gpu,
                &[("q.obj", QUAD)],
                &scene(
                    CAMERA,
                    LIGHT,
                    &object("q.obj", "transform: (scale: (2000, 1, 1))"),
                ),
                (1000, 1),
            )
        },
    }
}

pub(super) fn wide_depth_range() -> Case {
    Case {
        name: "near 1e-6 and far 1e9: two surfaces 1e-3 apart at distance 10",
        handling: "reversed-Z with a 32-bit float depth buffer keeps about 2^-23 relative precision at every distance, so surfaces 1e-4 of their distance apart still sort; the nearer (red) must win everywhere",
        run: |gpu| {
            let camera = "eye: (0, 0, 10), target: (0, 0, 0), near: 1e-6, far: 1e9";
            let objects = "(obj: \"q.obj\", material: Inline(emission: (1, 0, 0))), \
                (obj: \"q.obj\", transform: (translate: (0, 0, -0.001)), material: Inline(emission: (0, 1, 0)))";
            let mut probe = probe(
                gpu,
                &[("q.obj", QUAD)],
                &scene(camera, LIGHT, objects),
                (64, 64),
                0.0,
            )?;
            let green = probe.pixels.iter().filter(|p| p[1] > 0.0).count();
            let red = probe.pixels.iter().filter(|p| p[0] > 0.0).count();
            ensure(green == 0 && red > 0, || {
                format!("{red} red and {green} green pixels: depth did not sort")
            })?;
            Ok(format!(
                "{red} red pixels, 0 green; {}",
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn shadows_at_extreme_scale() -> Case {
    Case {
        name: "shadows of a scene 1e-3 and 1e4 across, 1e6 units from the origin",
        handling: "a shadow layer's light matrix is made relative to the eye in f64 and fitted to the scene's bounds (a directional light's cascades to the view's slices too), so its depth keeps its digits at any size and distance; point (cube) and directional shadows match the f64 shadow rays to 40 dB off silhouettes (42-47 measured), as the same scene does at unit size (the gap is the shadow edge: sharper than a pixel, shaded once a pixel, against 16 ray samples a pixel), and darken what the rays darken",
        run: |gpu| {
            let mut outcomes = Vec::new();
            for scale in [1e-3, 1e4] {
                for kind in ["point", "directional"] {
                    let scene = shadowed_scene(scale, kind);
                    let mut probe = probe(
                        gpu,
                        &[("q.obj", QUAD), ("c.obj", CUBE)],
                        &scene,
                        (160, 120),
                        0.0,
                    )
                    .map_err(|e| format!("{kind} at {scale}: {e}"))?;
                    let against = probe
                        .against_reference_at(4, 40.0)
                        .map_err(|e| format!("{kind} at {scale}: {e}"))?;
                    // What the same World shows unshadowed: the render must be darker there.
                    for mut light in probe.world.query::<&mut Light>().iter_mut(&mut probe.world) {
                        light.shadows = false;
                    }
                    let unshadowed = probe.reference(4);
                    let darker = probe
                        .pixels
                        .iter()
                        .zip(&unshadowed.pixels)
                        .filter(|(gpu, lit)| {
                            (0..3).all(|c| lit[c] - f64::from(gpu[c]) > 10.0 / 255.0)
                        })
                        .count();
                    ensure(darker > 300, || {
                        format!("{kind} at {scale}: only {darker} pixels in shadow")
                    })?;
                    outcomes.push(format!(
                        "{kind} at {scale}: {darker} pixels shadowed, {against}"
                    ));
                }
            }
            Ok(outcomes.join("; "))
        },
    }
}

/// A cube on a floor before a wall, lit by a `kind` light that casts its shadow on both, the
/// whole `scale` times its size at one unit and a million units out.
fn shadowed_scene(scale: f64, kind: &str) -> String {
    let offset = [1e6, 0.0, -1e6];
    let at = |p: [f64; 3]| {
        let [x, y, z] = [0, 1, 2].map(|i| p[i] * scale + offset[i]);
        format!("({x}, {y}, {z})")
    };
    let light = match kind {
        "point" => format!(
            "Point(position: {}, ambient: (0.1, 0.1, 0.1), shadows: true, marker: false)",
            at([0.0, 0.8, 0.0])
        ),
        _ => "Directional(direction: (-1, -1.5, -0.5), ambient: (0.1, 0.1, 0.1), shadows: true)"
            .to_string(),
    };
    format!(
        "Scene(camera: (eye: {}, target: {}, near: {}, far: {}), background: (0, 0, 0), lights: [{light}], objects: [
            (obj: \"q.obj\", transform: (translate: {}, rotate: (axis: (1, 0, 0), degrees: -90), scale: {})),
            (obj: \"q.obj\", transform: (translate: {}, rotate: (axis: (0, 1, 0), degrees: -90), scale: {})),
            (obj: \"c.obj\", transform: (translate: {}, scale: {}))])",
        at([0.0, 3.0, 6.0]),
        at([1.2, 0.5, 0.0]),
        0.05 * scale,
        100.0 * scale,
        at([0.0, 0.0, 0.0]),
        4.0 * scale,
        at([3.0, 1.0, 0.0]),
        2.0 * scale,
        at([1.4, 0.3, 0.0]),
        0.3 * scale,
    )
}
