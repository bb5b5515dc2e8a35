//! Cases of the meshes themselves, as OBJ files give them: faces with no area, normals of zero
//! length or NaN, polygons that are neither flat nor convex; and a scene with no mesh at all.

use glam::{DVec3, Vec3};

use super::Case;
use super::probe::{CAMERA, LIGHT, ensure, object, probe, scene, warnings_with};
use crate::ecs::components::Meshes;
use crate::render::PhongRenderer;

pub(super) fn degenerate_triangles() -> Case {
    Case {
        name: "degenerate triangles (zero area, collinear, repeated vertex)",
        handling: "faces whose Newell normal vanishes are dropped at load with a warning: they cover no pixel and have no direction to light",
        run: |gpu| {
            let obj =
                "v -1 -1 0\nv 1 -1 0\nv 2 -1 0\nv 1 1 0\nf 1 2 3\nf 1 1 4\nf 2 2 2\nf 1 2 4\n";
            let mut probe = probe(
                gpu,
                &[("d.obj", obj)],
                &scene(CAMERA, LIGHT, &object("d.obj", "")),
                (64, 64),
                0.0,
            )?;
            let dropped = warnings_with(&probe, "face has no area; dropped");
            ensure(dropped == 3, || format!("{dropped} faces dropped, not 3"))?;
            let meshes = probe.world.resource::<Meshes>();
            let triangles: usize = meshes.0.iter().map(|m| m.triangle_count()).sum();
            ensure(triangles == 1, || {
                format!("{triangles} triangles kept, not 1")
            })?;
            Ok(format!(
                "3 faces dropped, 1 kept; {}",
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn zero_and_nan_normals() -> Case {
    Case {
        name: "zero-length and NaN normals in the file",
        handling: "replaced at load by the face's Newell normal, with a warning; the shader's normalize has a fallback too",
        run: |gpu| {
            let obj = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nvn 0 0 0\nvn nan nan nan\nf 1//1 2//2 3//1\n";
            let mut probe = probe(
                gpu,
                &[("n.obj", obj)],
                &scene(CAMERA, LIGHT, &object("n.obj", "")),
                (64, 64),
                0.0,
            )?;
            let repaired = warnings_with(&probe, "normal replaced by the face normal");
            ensure(repaired == 1, || {
                format!("{repaired} faces repaired, not 1")
            })?;
            let meshes = probe.world.resource::<Meshes>();
            let normals: Vec<[f32; 3]> = meshes
                .0
                .iter()
                .flat_map(|m| m.vertices.iter().map(|v| v.normal))
                .collect();
            ensure(normals.iter().all(|n| *n == [0.0, 0.0, 1.0]), || {
                format!("normals {normals:?}, not the face's (0, 0, 1)")
            })?;
            Ok(format!(
                "every normal (0, 0, 1); {}",
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn non_planar_and_concave_polygons() -> Case {
    Case {
        name: "non-planar and concave polygons",
        handling: "Newell's method gives the average plane's normal for both; a polygon whose fan from its first corner would wind against it (here a U, whose first corner cannot see the notch) is ear-clipped in that plane instead, so every triangle winds the polygon's way",
        run: |gpu| {
            let corners = [
                [1.0, 3.0, 0.0],
                [0.0, 3.0, 0.2],
                [0.0, 0.0, 0.0],
                [3.0, 0.0, -0.2],
                [3.0, 3.0, 0.0],
                [2.0, 3.0, 0.1],
                [2.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ];
            let obj: String = corners
                .iter()
                .map(|[x, y, z]| format!("v {x} {y} {z}\n"))
                .chain(["f 1 2 3 4 5 6 7 8\n".to_string()])
                .collect();
            let mut probe = probe(
                gpu,
                &[("p.obj", &obj)],
                &scene(
                    "eye: (1.5, 1.5, 6), target: (1.5, 1.5, 0)",
                    LIGHT,
                    &object("p.obj", ""),
                ),
                (64, 64),
                0.0,
            )?;
            let expected = vector_area_normal(&corners.map(DVec3::from));
            let mesh = probe.world.resource::<Meshes>().0[0].clone();
            for v in &mesh.vertices {
                let off = (Vec3::from(v.normal).as_dvec3() - expected).length();
                ensure(off < 1e-6, || {
                    format!("normal {:?}, the vector area's {expected}", v.normal)
                })?;
            }
            for t in mesh.indices.chunks_exact(3) {
                let [a, b, c] =
                    [0, 1, 2].map(|k| Vec3::from(mesh.vertices[t[k] as usize].position).as_dvec3());
                let winding = (b - a).cross(c - a).dot(expected);
                ensure(winding > 0.0, || {
                    format!("a triangle winds against the polygon: {winding}")
                })?;
            }
            Ok(format!(
                "Newell normal {expected:.4}, {} triangles all winding with it; {}",
                mesh.triangle_count(),
                probe.against_reference()?
            ))
        },
    }
}

pub(super) fn empty_scene() -> Case {
    Case {
        name: "an empty scene",
        handling: "draws the background; no pipeline is even built",
        run: |gpu| {
            let probe = probe(gpu, &[], &scene(CAMERA, LIGHT, ""), (16, 16), 0.0)?;
            let pipelines = probe.world.resource::<PhongRenderer>().pipeline_count();
            ensure(probe.lit_pixels() == 0 && pipelines == 0, || {
                format!(
                    "{} pixels lit, {pipelines} pipelines built",
                    probe.lit_pixels()
                )
            })?;
            Ok("the background alone, no pipeline built".into())
        },
    }
}

/// The unit normal of a polygon's vector area, summed as cross products over the fan from its
/// first corner: the same vector Newell's method gives the loader, by other arithmetic.
fn vector_area_normal(points: &[DVec3]) -> DVec3 {
    let first = points[0];
    points
        .windows(2)
        .skip(1)
        .map(|pair| (pair[0] - first).cross(pair[1] - first))
        .sum::<DVec3>()
        .normalize()
}
