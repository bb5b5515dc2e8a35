//! Cases of what a part's transform can be: scaled to nothing on every axis or on one, mirrored,
//! stretched, NaN; and the pose an animation gives it after 1e9 s.

use bevy_ecs::prelude::*;
use glam::{DQuat, DVec3};

use super::Case;
use super::probe::{
    CAMERA, CUBE, LIGHT, Probe, QUAD, ensure, matches_reference, object, probe, refused, scene,
};
use crate::core::transform::{SingularTransform, Transform};
use crate::ecs::components::{MeshId, WorldMatrices};
use crate::render::PhongRenderer;
use crate::report::exact;

pub(super) fn zero_scale() -> Case {
    Case {
        name: "zero scale",
        handling: "the model matrix is singular, so normals are undefined: the part is refused when its matrices are made and gets no record slot; the rest of the scene draws",
        run: |gpu| {
            let objects = format!(
                "(name: \"flat\", obj: \"f.obj\", transform: (scale: (0, 0, 0))), {}",
                object("q.obj", "transform: (translate: (0, 0, -1))")
            );
            let mut probe = probe(
                gpu,
                &[
                    ("q.obj", QUAD),
                    ("f.obj", "v -1 -1 0\nv 1 -1 0\nv 1 1 0\ng flat\nf 1 2 3\n"),
                ],
                &scene(CAMERA, LIGHT, &objects),
                (64, 64),
                0.0,
            )?;
            let flat = probe.part("flat").ok_or("no part 'flat'")?;
            singular_part_skipped(&mut probe, flat)?;
            ensure(probe.lit_pixels() > 0, || {
                "the rest of the scene is not drawn".into()
            })?;
            Ok(format!("refused, no slot; {}", probe.against_reference()?))
        },
    }
}

pub(super) fn negative_scale() -> Case {
    Case {
        name: "negative scale (mirror)",
        handling: "the normal matrix follows the geometry and the shader flips its front-face test where the determinant is negative",
        run: |gpu| {
            matches_reference(
                gpu,
                &[("c.obj", CUBE)],
                &scene(
                    "eye: (3, 2, 4), target: (0, 0, 0)",
                    LIGHT,
                    &object("c.obj", "transform: (scale: (-1, 1, 1))"),
                ),
                (64, 64),
            )
        },
    }
}

pub(super) fn non_uniform_scale() -> Case {
    Case {
        name: "non-uniform scale",
        handling: "lit through the inverse-transpose normal matrix (tests check perpendicularity)",
        run: |gpu| {
            matches_reference(
                gpu,
                &[("c.obj", CUBE)],
                &scene(
                    "eye: (3, 2, 4), target: (0, 0, 0)",
                    LIGHT,
                    &object("c.obj", "transform: (scale: (2, 0.1, 1))"),
                ),
                (64, 64),
            )
        },
    }
}

pub(super) fn singular_matrix() -> Case {
    Case {
        name: "singular matrix (one axis scaled to 0)",
        handling: "as zero scale: |det| over the column lengths below 1e-9 means refused, with no slot; seen from above, where the flattened cube would cover the middle, the quad below shows",
        run: |gpu| {
            let objects = "(name: \"box\", obj: \"c.obj\", transform: (scale: (1, 0, 1)), material: Inline(emission: (1, 0, 0))), \
                (obj: \"q.obj\", transform: (translate: (0, -2, 0), rotate: (axis: (1, 0, 0), degrees: -90), scale: (3, 3, 1)), material: Inline(emission: (0, 0.5, 0)))";
            let mut probe = probe(
                gpu,
                &[("c.obj", CUBE), ("q.obj", QUAD)],
                &scene(
                    "eye: (0, 4, 0), target: (0, 0, 0), up: (0, 0, -1)",
                    LIGHT,
                    objects,
                ),
                (64, 64),
                0.0,
            )?;
            let flat = probe.part("c").ok_or("no part of the box")?;
            singular_part_skipped(&mut probe, flat)?;
            let centre = probe.pixel(32, 32);
            ensure(centre == [0.0, 0.5, 0.0], || {
                format!("the middle is {centre:?}, not the quad below (0, 0.5, 0)")
            })?;
            Ok(format!(
                "refused, no slot, the quad below shows; {}",
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn nan_in_a_transform() -> Case {
    Case {
        name: "NaN in a transform",
        handling: "refused when the scene is read, naming the field",
        run: |gpu| {
            refused(
                gpu,
                &[("q.obj", QUAD)],
                &scene(
                    CAMERA,
                    LIGHT,
                    &object("q.obj", "transform: (translate: (NaN, 0, 0))"),
                ),
                "transform.translate [NaN, 0.0, 0.0] is not finite",
            )
        },
    }
}

pub(super) fn animation_at_a_billion_seconds() -> Case {
    Case {
        name: "animation time 1e9 s",
        handling: "scene time is f64 and every curve wraps it by its period before anything becomes f32: the pose matches the closed form worked in integers, where an f32 clock would be off by most of a turn",
        run: |gpu| {
            let objects = object(
                "c.obj",
                "animations: [Orbit(center: (0, 0, 0), axis: (0, 1, 0), radius: 0.5, period: 7.3), Spin(axis: (1, 1, 0), period: 3.1)]",
            );
            let mut probe = probe(
                gpu,
                &[("c.obj", CUBE)],
                &scene("eye: (3, 2, 6), target: (0, 0, 0)", LIGHT, &objects),
                (64, 64),
                1e9,
            )?;
            let seconds = 1_000_000_000;
            let orbit = exact::cycle_angle(seconds, 7.3);
            let start = DVec3::Y.any_orthonormal_vector() * 0.5;
            let expected_position = DQuat::from_axis_angle(DVec3::Y, orbit) * start;
            let spin = exact::cycle_angle(seconds, 3.1);
            let expected_rotation =
                DQuat::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), spin);
            let mut cubes = probe.world.query_filtered::<&Transform, With<MeshId>>();
            let pose = *cubes.iter(&probe.world).next().ok_or("no cube")?;
            let position_error = (pose.translation - expected_position).length();
            let rotation_error = exact::angle_between(pose.rotation, expected_rotation);
            ensure(position_error < 1e-6 && rotation_error < 1e-6, || {
                format!(
                    "at 1e9 s the cube is {position_error:e} from its place and {rotation_error:e} rad off its turn"
                )
            })?;
            Ok(format!(
                "pose within {position_error:.1e} and {rotation_error:.1e} rad of the integer closed form; {}",
                probe.against_reference()?
            ))
        },
    }
}

/// A part must be refused as singular, get no record slot, and the rest of the scene draw.
fn singular_part_skipped(probe: &mut Probe, part: Entity) -> Result<(), String> {
    let matrices = probe
        .world
        .get::<WorldMatrices>(part)
        .ok_or("the part has no matrices")?;
    ensure(matrices.0 == Err(SingularTransform::Singular), || {
        format!("the part's matrices were {:?}", matrices.0)
    })?;
    let renderer = probe.world.resource::<PhongRenderer>();
    ensure(!renderer.has_slot(part), || {
        "the singular part got a record slot".into()
    })
}
