//! Smooth normals for faces the file gives none: each corner's normal is the angle-weighted sum
//! of the face normals meeting at its position, over the faces of its smoothing group whose
//! normal lies within the crease angle of its own. (Corners that then agree are welded into one
//! vertex once a part's pieces are joined: `MeshData::weld`.)
//!
//! Angle weights (Thürmer and Wüthrich) make the result independent of how a polygon is split
//! into triangles: a quad's two triangles together weigh what the quad's corner angle does.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

use crate::core::mesh::MeshData;

/// A corner lit by its face's own normal, waiting to be smoothed: the vertex of one run's mesh
/// that the builder made for it, the file's position it stands on, and the smoothing group of
/// its face.
#[derive(Clone, Copy, Debug)]
pub(super) struct FlatCorner {
    pub vertex: u32,
    pub position: u32,
    /// 0 is `s off`: the corner stays flat.
    pub group: u32,
}

/// Gives the flat corners of `meshes` (one list of corners per mesh) smooth normals, the
/// faces meeting at a position across all the meshes counting, split where face normals differ
/// by more than `crease_degrees`.
pub(super) fn smooth(meshes: &mut [(&mut MeshData, &[FlatCorner])], crease_degrees: f32) {
    let cos_crease = f64::from(crease_degrees).to_radians().cos();
    let angles: Vec<Vec<f64>> = meshes
        .iter()
        .map(|(mesh, flat)| corner_angles(mesh, flat))
        .collect();
    let corners = flat_corners(meshes);
    // Corners grouped by place in one counting pass: a place's corners lie together in
    // `order`, `first[place]..first[place + 1]`.
    let places = corners
        .iter()
        .map(|c| c.place)
        .max()
        .map_or(0, |p| p as usize + 1);
    let mut first = vec![0u32; places + 1];
    for corner in &corners {
        first[corner.place as usize + 1] += 1;
    }
    for place in 0..places {
        first[place + 1] += first[place];
    }
    let mut next = first.clone();
    let mut order = vec![0u32; corners.len()];
    for (i, corner) in corners.iter().enumerate() {
        let at = &mut next[corner.place as usize];
        order[*at as usize] = i as u32;
        *at += 1;
    }
    let mut at_place: Vec<&Corner> = Vec::new();
    let mut faces = Vec::new();
    for place in 0..places {
        at_place.clear();
        at_place.extend(
            order[first[place] as usize..first[place + 1] as usize]
                .iter()
                .map(|&i| &corners[i as usize]),
        );
        at_place.sort_unstable_by_key(|c| c.group);
        for same_group in at_place.chunk_by(|a, b| a.group == b.group) {
            // Every face normal of the place is read before any corner's is smoothed.
            faces.clear();
            faces.extend(same_group.iter().map(|c| {
                let normal = meshes[c.mesh as usize].0.vertices[c.vertex as usize].normal;
                let angle = angles[c.mesh as usize][c.vertex as usize];
                (Vec3::from(normal).as_dvec3(), angle)
            }));
            smooth_one_place(meshes, same_group, &faces, cos_crease);
        }
    }
}

/// Every flat corner still to be smoothed, with its place: corners at one position (written
/// once or several times in the file) share a place, whichever mesh they are in.
fn flat_corners(meshes: &[(&mut MeshData, &[FlatCorner])]) -> Vec<Corner> {
    let mut place_of_bits: HashMap<[u32; 3], u32, foldhash::fast::RandomState> = HashMap::default();
    // The place of each file position met so far, or `NONE`: most corners share a position
    // with others, so few are looked up by their bits.
    const NONE: u32 = u32::MAX;
    let mut place_of_position: Vec<u32> = Vec::new();
    let smoothed = |flat: &[FlatCorner]| flat.iter().filter(|c| c.group != 0).count();
    // Exactly as many as there are: a file of 10^7 faces has 3 * 10^7 of them.
    let mut corners = Vec::with_capacity(meshes.iter().map(|(_, flat)| smoothed(flat)).sum());
    for (mesh_index, (mesh, flat)) in meshes.iter().enumerate() {
        for corner in flat.iter().filter(|c| c.group != 0) {
            let vertex = &mesh.vertices[corner.vertex as usize];
            let position = corner.position as usize;
            if place_of_position.len() <= position {
                place_of_position.resize(position + 1, NONE);
            }
            if place_of_position[position] == NONE {
                let next = place_of_bits.len() as u32;
                // -0 and 0 are one place: adding 0 turns the one into the other.
                let bits = vertex.position.map(|c| (c + 0.0).to_bits());
                place_of_position[position] = *place_of_bits.entry(bits).or_insert(next);
            }
            corners.push(Corner {
                place: place_of_position[position],
                group: corner.group,
                mesh: mesh_index as u32,
                vertex: corner.vertex,
            });
        }
    }
    corners
}

/// The angle each flat vertex's face has at it (0 for vertices not to be smoothed).
fn corner_angles(mesh: &MeshData, flat: &[FlatCorner]) -> Vec<f64> {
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
    angle_at
}

/// Smooths the corners of one place and smoothing group, given each one's face normal and its
/// face's angle at it.
fn smooth_one_place(
    meshes: &mut [(&mut MeshData, &[FlatCorner])],
    corners: &[&Corner],
    faces: &[(DVec3, f64)],
    cos_crease: f64,
) {
    // The crease test is quadratic in the corners at a place. A real mesh has a handful
    // there; a hostile file could put a million, which then share one normal.
    let creased = corners.len() <= MAX_CORNERS_CREASED;
    let all: DVec3 = faces.iter().map(|(normal, angle)| *normal * *angle).sum();
    for (corner, (own, _)) in corners.iter().zip(faces) {
        let sum: DVec3 = if creased {
            faces
                .iter()
                .filter(|(normal, _)| normal.dot(*own) >= cos_crease)
                .map(|(normal, angle)| *normal * *angle)
                .sum()
        } else {
            all
        };
        if let Some(smooth) = sum.try_normalize() {
            meshes[corner.mesh as usize].0.vertices[corner.vertex as usize].normal =
                smooth.as_vec3().to_array();
        }
    }
}

/// The most corners at one place whose faces are told apart by the crease angle.
const MAX_CORNERS_CREASED: usize = 1024;

/// A flat corner while it is smoothed: 16 bytes, since a large file has tens of millions. Its
/// face's normal is its vertex's until smoothed, its face's angle at it in `corner_angles`.
struct Corner {
    /// Corners at one place in one smoothing group may share a normal.
    place: u32,
    group: u32,
    mesh: u32,
    vertex: u32,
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
            unlit: false,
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
        // The two faces' corners there agree now: one vertex.
        assert_eq!(at_origin.len(), 1);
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
    fn corners_that_agree_after_smoothing_are_one_vertex_and_those_that_differ_stay_apart() {
        // A smooth strip of four quads: 10 positions, 16 corners.
        let strip = "v 0 0 0\nv 1 0 0.1\nv 2 0 0\nv 3 0 0.1\nv 4 0 0
v 0 1 0\nv 1 1 0.1\nv 2 1 0\nv 3 1 0.1\nv 4 1 0
f 1 2 7 6\nf 2 3 8 7\nf 3 4 9 8\nf 4 5 10 9\n";
        let obj = read(strip, Normals::Smooth(60.0));
        let mesh = &obj.parts[0].mesh;
        assert_eq!(mesh.vertices.len(), 10, "a vertex per position");
        assert_eq!(mesh.indices.len(), 8 * 3);
        assert!(
            mesh.indices
                .iter()
                .all(|&i| (i as usize) < mesh.vertices.len())
        );
        // The same strip with its uvs running on across the first two quads and starting
        // again at x = 2 (a seam), its last quad `s off`: welded where the uvs agree, two
        // vertices either side of the seam, and the flat quad's four corners its own.
        let seamed = "v 0 0 0\nv 1 0 0.1\nv 2 0 0\nv 3 0 0.1\nv 4 0 0
v 0 1 0\nv 1 1 0.1\nv 2 1 0\nv 3 1 0.1\nv 4 1 0
vt 0 0\nvt 0.5 0\nvt 1 0\nvt 0 1\nvt 0.5 1\nvt 1 1\nvt 0 0\nvt 0.5 0\nvt 0 1\nvt 0.5 1
f 1/1 2/2 7/5 6/4\nf 2/2 3/3 8/6 7/5\nf 3/7 4/8 9/10 8/9\ns off\nf 4 5 10 9\n";
        let obj = read(seamed, Normals::Smooth(60.0));
        let vertices: usize = obj.parts.iter().map(|p| p.mesh.vertices.len()).sum();
        // Positions 1, 2, 6, 7 one each; 3 and 8 two each; 4 and 9 one each and the flat
        // quad's; 5 and 10 the flat quad's.
        assert_eq!(vertices, 4 + 4 + 2 + 4);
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
