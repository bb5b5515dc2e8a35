//! Tangents for normal maps: MikkTSpace, the tangent space Blender, Substance and glTF bake
//! normal maps in, so a map made by them reads as it was made. Only a part with a normal map
//! gets them; every other mesh holds none.

use std::collections::HashMap;

use bevy_mikktspace::{Geometry, TangentSpace};
use glam::Vec3;

use crate::core::mesh::MeshData;

impl MeshData {
    /// The mesh with a MikkTSpace tangent at every vertex. Where the triangles meeting at a
    /// vertex want different tangents (a seam the tangents split, a mirrored half whose
    /// bitangent turns), the vertex is copied for each, as MikkTSpace's own welding splits it.
    /// A corner MikkTSpace gives no tangent (a triangle with no area in position or in uv,
    /// and no neighbour to lend one) takes any direction across its normal.
    pub fn with_tangents(&self) -> MeshData {
        let mut corners = Corners {
            mesh: self,
            found: vec![None; self.indices.len()],
        };
        // Its error type has no values: generation cannot fail.
        let _ = bevy_mikktspace::generate_tangents(&mut corners);
        let found = corners.found;
        let mut mesh = self.clone();
        let mut tangents: Vec<Option<[f32; 4]>> = vec![None; mesh.vertices.len()];
        let mut copies: HashMap<(u32, [u32; 4]), u32> = HashMap::new();
        for (corner, tangent) in found.into_iter().enumerate() {
            let vertex = mesh.indices[corner];
            let tangent = tangent
                .unwrap_or_else(|| across(Vec3::from(mesh.vertices[vertex as usize].normal)));
            match tangents[vertex as usize] {
                None => tangents[vertex as usize] = Some(tangent),
                Some(held) if held == tangent => {}
                Some(_) => {
                    let key = (vertex, tangent.map(f32::to_bits));
                    mesh.indices[corner] = *copies.entry(key).or_insert_with(|| {
                        mesh.vertices.push(mesh.vertices[vertex as usize]);
                        if !mesh.colors.is_empty() {
                            mesh.colors.push(mesh.colors[vertex as usize]);
                        }
                        tangents.push(Some(tangent));
                        (mesh.vertices.len() - 1) as u32
                    });
                }
            }
        }
        // A vertex only segments or points use has no triangle to take a tangent from.
        mesh.tangents = (tangents.into_iter().enumerate())
            .map(|(k, t)| t.unwrap_or_else(|| across(Vec3::from(mesh.vertices[k].normal))))
            .collect();
        mesh
    }
}

/// A unit direction across `normal`, with the bitangent's sign positive.
fn across(normal: Vec3) -> [f32; 4] {
    normal
        .try_normalize()
        .unwrap_or(Vec3::Z)
        .any_orthonormal_vector()
        .extend(1.0)
        .to_array()
}

/// The mesh's triangles as MikkTSpace reads them, and what it gives each corner.
struct Corners<'a> {
    mesh: &'a MeshData,
    found: Vec<Option<[f32; 4]>>,
}

impl Corners<'_> {
    fn vertex(&self, face: usize, corner: usize) -> &crate::core::mesh::Vertex {
        &self.mesh.vertices[self.mesh.indices[3 * face + corner] as usize]
    }
}

impl Geometry for Corners<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).position
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).normal
    }

    /// As the file wrote it: a mesh holds `v` flipped (image rows run down, see the OBJ
    /// reader), and normal maps are baked with `v`, and the bitangent, up the image.
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let [u, v] = self.vertex(face, vert).uv;
        [u, 1.0 - v]
    }

    fn set_tangent(&mut self, tangent_space: Option<TangentSpace>, face: usize, vert: usize) {
        self.found[3 * face + vert] = tangent_space.map(|t| t.tangent_encoded());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::mesh::Vertex;

    /// A vertex whose file wrote `vt u v`: the mesh holds `v` flipped.
    fn vertex(position: [f32; 3], normal: [f32; 3], [u, v]: [f32; 2]) -> Vertex {
        Vertex {
            position,
            normal,
            uv: [u, 1.0 - v],
        }
    }

    /// A unit quad in the xy plane facing +z, its uv running along x and y, or with `u`
    /// running the other way (mirrored).
    fn quad(mirrored: bool) -> MeshData {
        let u = |x: f32| if mirrored { 1.0 - x } else { x };
        let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        MeshData {
            vertices: corners
                .map(|[x, y]| vertex([x, y, 0.0], [0.0, 0.0, 1.0], [u(x), y]))
                .to_vec(),
            indices: vec![0, 1, 2, 0, 2, 3],
            has_uvs: true,
            ..MeshData::default()
        }
    }

    #[test]
    fn a_flat_quad_gets_the_direction_u_grows_in_and_a_sign_for_mirrored_uvs() {
        let plain = quad(false).with_tangents();
        assert_eq!(plain.vertices.len(), 4);
        for t in &plain.tangents {
            assert!((Vec3::from_slice(t) - Vec3::X).length() < 1e-6, "{t:?}");
            assert_eq!(t[3], 1.0);
        }
        // u running along −x: the tangent turns to −x, and the bitangent (+y, where v grows)
        // is then −(normal × tangent): the sign says so.
        let mirrored = quad(true).with_tangents();
        for t in &mirrored.tangents {
            assert!((Vec3::from_slice(t) + Vec3::X).length() < 1e-6, "{t:?}");
            assert_eq!(t[3], -1.0);
        }
    }

    #[test]
    fn a_sphere_gets_the_direction_of_growing_longitude() {
        // A uv sphere: u the longitude, v the latitude, smooth normals.
        let (rings, segments) = (16, 32);
        let mut mesh = MeshData {
            has_uvs: true,
            ..MeshData::default()
        };
        for ring in 0..=rings {
            let v = ring as f32 / rings as f32;
            let latitude = (v - 0.5) * std::f32::consts::PI;
            for segment in 0..=segments {
                let u = segment as f32 / segments as f32;
                let longitude = u * std::f32::consts::TAU;
                let p = [
                    latitude.cos() * longitude.cos(),
                    latitude.sin(),
                    -latitude.cos() * longitude.sin(),
                ];
                mesh.vertices.push(vertex(p, p, [u, v]));
            }
        }
        let at = |ring: u32, segment: u32| ring * (segments + 1) + segment;
        for ring in 0..rings {
            for segment in 0..segments {
                let (a, b) = (at(ring, segment), at(ring, segment + 1));
                let (c, d) = (at(ring + 1, segment + 1), at(ring + 1, segment));
                mesh.indices.extend([a, b, c, a, c, d]);
            }
        }
        let mesh = mesh.with_tangents();
        let mut worst: f32 = 0.0;
        for (v, t) in mesh.vertices.iter().zip(&mesh.tangents) {
            let p = Vec3::from(v.position);
            // Away from the poles, where longitude has no direction.
            if p.y.abs() > 0.9 {
                continue;
            }
            let east = Vec3::new(p.z, 0.0, -p.x).normalize();
            worst = worst.max(Vec3::from_slice(t).angle_between(east).to_degrees());
            assert_eq!(t[3], 1.0);
        }
        // Each triangle's tangent is its own plane's, which a coarse sphere (11.25° a segment)
        // tilts from the analytic one: 1.1° at the equator, 4.7° at 64° of latitude.
        assert!(worst < 6.0, "{worst} degrees off the analytic tangent");
    }

    #[test]
    fn corners_that_disagree_split_their_vertex() {
        // Two quads sharing an edge's vertices, the second with u running backward: the shared
        // vertices need both signs, so they are copied.
        let mut mesh = quad(false);
        mesh.vertices.extend(
            [[1.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0]]
                .map(|[x, y]| vertex([x, y, 0.0], [0.0, 0.0, 1.0], [2.0 - x, y])),
        );
        // The second quad reuses vertices 1 and 2 where its own 4 and 7 sit (same uv: 1, y).
        mesh.indices.extend([1, 5, 6, 1, 6, 2]);
        let mesh = mesh.with_tangents();
        let signs: Vec<f32> = mesh
            .indices
            .iter()
            .map(|&k| mesh.tangents[k as usize][3])
            .collect();
        assert_eq!(&signs[..6], [1.0; 6]);
        assert_eq!(&signs[6..], [-1.0; 6]);
        assert_eq!(mesh.tangents.len(), mesh.vertices.len());
        assert!(mesh.vertices.len() > 8, "{}", mesh.vertices.len());
    }
}
