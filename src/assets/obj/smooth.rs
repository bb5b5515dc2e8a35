//! Smooth normals for faces the file gives none: each corner's normal is the angle-weighted sum
//! of the face normals meeting at its position, over the faces of its smoothing group whose
//! normal lies within the crease angle of its own.
//!
//! Angle weights (Thürmer and Wüthrich) make the result independent of how a polygon is split
//! into triangles: a quad's two triangles together weigh what the quad's corner angle does.

use glam::{DVec3, Vec3};

use crate::core::mesh::MeshData;

/// A corner lit by its face's own normal, waiting to be smoothed: the vertex of one run's mesh
/// that the builder made for it, and the smoothing group of its face.
#[derive(Clone, Copy, Debug)]
pub(super) struct FlatCorner {
    pub vertex: u32,
    /// 0 is `s off`: the corner stays flat.
    pub group: u32,
}

/// Gives the flat corners of `meshes` (one list of corners per mesh) smooth normals, the
/// faces meeting at a position across all the meshes counting, split where face normals differ
/// by more than `crease_degrees`.
pub(super) fn smooth(meshes: &mut [(&mut MeshData, &[FlatCorner])], crease_degrees: f32) {
    let cos_crease = f64::from(crease_degrees).to_radians().cos();
    let mut corners: Vec<Corner> = Vec::new();
    for (mesh_index, (mesh, flat)) in meshes.iter().enumerate() {
        // The angle each flat vertex's face has there: NaN for vertices not to be smoothed.
        let mut angle_at = vec![f64::NAN; mesh.vertices.len()];
        for corner in flat.iter().filter(|c| c.group != 0) {
            angle_at[corner.vertex as usize] = 0.0;
        }
        for triangle in mesh.indices.chunks_exact(3) {
            let position =
                |i: usize| Vec3::from(mesh.vertices[triangle[i] as usize].position).as_dvec3();
            for (i, &vertex) in triangle.iter().enumerate() {
                let angle = &mut angle_at[vertex as usize];
                if angle.is_nan() {
                    continue;
                }
                let (a, b, c) = (position(i), position((i + 1) % 3), position((i + 2) % 3));
                let corner_angle = (b - a).angle_between(c - a);
                // A corner of a triangle with no area has no angle to weigh by.
                if corner_angle.is_finite() {
                    *angle += corner_angle;
                }
            }
        }
        for corner in flat.iter().filter(|c| c.group != 0) {
            let vertex = &mesh.vertices[corner.vertex as usize];
            corners.push(Corner {
                // -0 and 0 are one place: adding 0 turns the one into the other.
                place: (vertex.position.map(|c| (c + 0.0).to_bits()), corner.group),
                mesh: mesh_index,
                vertex: corner.vertex,
                normal: Vec3::from(vertex.normal).as_dvec3(),
                angle: angle_at[corner.vertex as usize],
            });
        }
    }
    // Corners at one place in one group become neighbours.
    corners.sort_unstable_by_key(|c| c.place);
    for same_place in corners.chunk_by(|a, b| a.place == b.place) {
        // The crease test is quadratic in the corners at a place. A real mesh has a handful
        // there; a hostile file could put a million, which then share one normal.
        let creased = same_place.len() <= MAX_CORNERS_CREASED;
        let all: DVec3 = same_place.iter().map(|c| c.normal * c.angle).sum();
        for corner in same_place {
            let sum: DVec3 = if creased {
                same_place
                    .iter()
                    .filter(|other| other.normal.dot(corner.normal) >= cos_crease)
                    .map(|other| other.normal * other.angle)
                    .sum()
            } else {
                all
            };
            if let Some(smooth) = sum.try_normalize() {
                meshes[corner.mesh].0.vertices[corner.vertex as usize].normal =
                    smooth.as_vec3().to_array();
            }
        }
    }
}

/// The most corners at one place whose faces are told apart by the crease angle.
const MAX_CORNERS_CREASED: usize = 1024;

/// A flat corner while it is smoothed.
struct Corner {
    /// Its position's bits and its smoothing group: corners that may share a normal.
    place: ([u32; 3], u32),
    mesh: usize,
    vertex: u32,
    /// Its face's normal.
    normal: DVec3,
    /// Its face's angle at it.
    angle: f64,
}

#[cfg(test)]
mod tests {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};
    use std::path::Path;

    use glam::DVec3;

    use crate::assets::obj::{ObjFile, ReadOptions, read_obj};
    use crate::scene::{Groups, Normals};

    fn read(text: &str, normals: Normals) -> ObjFile {
        let options = ReadOptions {
            groups: Groups::Standard,
            normals,
        };
        let bytes = text.as_bytes();
        read_obj(bytes, bytes.len() as u64, Path::new("t.obj"), options, None).expect("parses")
    }

    /// Every vertex normal of every part with its position, in f64.
    fn normals_at(obj: &ObjFile) -> Vec<(DVec3, DVec3)> {
        obj.parts
            .iter()
            .flat_map(|part| &part.mesh.vertices)
            .map(|v| {
                (
                    glam::Vec3::from(v.position).as_dvec3(),
                    glam::Vec3::from(v.normal).as_dvec3(),
                )
            })
            .collect()
    }

    const CUBE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

    #[test]
    fn a_cube_keeps_its_edges_below_the_crease_and_rounds_its_corners_above_it() {
        for (position, normal) in normals_at(&read(CUBE, Normals::Smooth(60.0))) {
            let axes = normal.to_array().iter().filter(|c| c.abs() == 1.0).count();
            assert_eq!(axes, 1, "at {position} the normal {normal} is a face's");
        }
        for (position, normal) in normals_at(&read(CUBE, Normals::Smooth(100.0))) {
            // Three faces at right angles, each with a 90° corner: the diagonal out of the cube.
            let outward = (position - DVec3::splat(0.5)).normalize();
            assert!(
                (normal - outward).length() < 1e-6,
                "at {position}: {normal}, not {outward}"
            );
        }
    }

    #[test]
    fn faces_weigh_by_their_angle_at_the_corner_not_by_area_or_triangle_count() {
        // At the origin: a quad in z = 0 with a 90° corner there (two fan triangles of 45°
        // each), and a long thin triangle in x = 0 with a 30° corner there. Angles weigh 3:1;
        // triangle counts would weigh 2:1, areas 1:4.3.
        let text =
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 0 2.5 4.330127\nf 1 2 3 4\nf 1 6 5\n";
        let obj = read(text, Normals::Smooth(180.0));
        let expected = (DVec3::Z * FRAC_PI_2 + DVec3::X * FRAC_PI_6).normalize();
        let at_origin: Vec<DVec3> = normals_at(&obj)
            .into_iter()
            .filter(|(p, _)| *p == DVec3::ZERO)
            .map(|(_, n)| n)
            .collect();
        assert_eq!(at_origin.len(), 2);
        for normal in at_origin {
            assert!(
                (normal - expected).length() < 1e-6,
                "{normal}, not {expected}"
            );
        }
    }

    #[test]
    fn smoothing_groups_and_s_off_keep_faces_apart() {
        // Two faces folded by 30° along x = 1.
        let fold = |first: &str, second: &str| {
            format!(
                "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0.57735\nv 2 1 0.57735
{first}\nf 1 2 3 4\n{second}\nf 2 5 6 3\n"
            )
        };
        let flat_on_the_fold = |obj: &ObjFile| {
            normals_at(obj)
                .iter()
                .filter(|(p, _)| p.x == 1.0)
                .all(|(_, n)| (*n - DVec3::Z).length() < 1e-6 || (n.z - 0.866).abs() < 1e-3)
        };
        assert!(!flat_on_the_fold(&read(
            &fold("s 1", "s 1"),
            Normals::Smooth(60.0)
        )));
        assert!(!flat_on_the_fold(&read(
            &fold("", ""),
            Normals::Smooth(60.0)
        )));
        assert!(flat_on_the_fold(&read(
            &fold("s 1", "s 2"),
            Normals::Smooth(60.0)
        )));
        assert!(flat_on_the_fold(&read(
            &fold("s off", "s off"),
            Normals::Smooth(60.0)
        )));
        assert!(flat_on_the_fold(&read(&fold("", ""), Normals::File)));
    }

    #[test]
    fn a_sphere_without_normals_gets_normals_within_a_degree_of_radial() {
        // A latitude-longitude sphere of radius 2, 24 x 48 quads, no vn.
        let (rings, segments) = (24, 48);
        let mut text = String::new();
        for ring in 0..=rings {
            let theta = std::f64::consts::PI * f64::from(ring) / f64::from(rings);
            for segment in 0..segments {
                let phi = std::f64::consts::TAU * f64::from(segment) / f64::from(segments);
                let p = DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                ) * 2.0;
                // Six decimals, as exporters write: the poles' points are then one point.
                text.push_str(&format!("v {:.6} {:.6} {:.6}\n", p.x, p.y, p.z));
            }
        }
        for ring in 0..rings {
            for segment in 0..segments {
                let at = |r: u32, s: u32| r * segments + s % segments + 1;
                let (a, b) = (at(ring, segment), at(ring, segment + 1));
                let (c, d) = (at(ring + 1, segment + 1), at(ring + 1, segment));
                text.push_str(&format!("f {a} {b} {c} {d}\n"));
            }
        }
        // The largest angle between a vertex normal and the radial line through its vertex.
        let worst_off_radial = |normals: Normals| {
            normals_at(&read(&text, normals))
                .iter()
                .map(|(p, n)| {
                    n.angle_between(-p.normalize())
                        .min(n.angle_between(p.normalize()))
                })
                .fold(0.0f64, f64::max)
        };
        let worst = worst_off_radial(Normals::Smooth(60.0));
        assert!(
            worst.to_degrees() < 1.0,
            "a normal is {:.2}° off radial",
            worst.to_degrees()
        );
        let worst_flat = worst_off_radial(Normals::File);
        assert!(
            worst_flat.to_degrees() > 3.0,
            "flat faces are {:.2}° off",
            worst_flat.to_degrees()
        );
    }

    #[test]
    fn file_normals_stay_under_smooth_and_go_under_flat() {
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 1 1\nf 1//1 2//1 3//1\n";
        let diagonal = DVec3::ONE.normalize();
        for (_, normal) in normals_at(&read(text, Normals::Smooth(60.0))) {
            assert!((normal - diagonal).length() < 1e-6);
        }
        for (_, normal) in normals_at(&read(text, Normals::Flat)) {
            assert_eq!(normal, DVec3::Z);
        }
    }
}
