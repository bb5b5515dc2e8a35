//! Faces → one part's triangle mesh: fan split, normals from the file or by Newell's method, and
//! vertices shared where every attribute agrees.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

use super::{Attributes, Corner};
use crate::core::mesh::{MeshData, Vertex};

/// Fan-splits faces into one part's mesh, sharing vertices that agree in every attribute.
#[derive(Default)]
pub(super) struct MeshBuilder {
    pub mesh: MeshData,
    /// (position, uv, normal source) → vertex index. The normal source is a file normal's index,
    /// or the face number with bit 32 set where the face normal is used.
    vertex_of: HashMap<(u32, u32, u64), u32>,
    faces_seen: u64,
}

const NO_UV: u32 = u32::MAX;
const FACE_NORMAL_TAG: u64 = 1 << 32;

pub(super) enum FaceOutcome {
    Added,
    NormalRepaired,
    NoArea,
}

impl MeshBuilder {
    pub fn add_face(&mut self, attributes: &Attributes, corners: &[Corner]) -> FaceOutcome {
        self.faces_seen += 1;
        let positions: Vec<Vec3> = corners
            .iter()
            .map(|c| attributes.positions[c.position as usize])
            .collect();
        let Some(face_normal) = newell_normal(&positions) else {
            return FaceOutcome::NoArea;
        };
        let mut repaired_normal = false;
        let indices: Vec<u32> = corners
            .iter()
            .map(|corner| {
                let file_normal = corner
                    .normal
                    .map(|n| attributes.normals[n as usize])
                    .filter(|n| n.is_finite() && n.length_squared() > 0.0);
                if corner.normal.is_some() && file_normal.is_none() {
                    repaired_normal = true;
                }
                let (normal, normal_key) = match file_normal {
                    Some(n) => (n.normalize(), u64::from(corner.normal.unwrap_or_default())),
                    None => (face_normal, FACE_NORMAL_TAG | self.faces_seen),
                };
                let uv_index = corner.uv.unwrap_or(NO_UV);
                let key = (corner.position, uv_index, normal_key);
                *self.vertex_of.entry(key).or_insert_with(|| {
                    let uv = corner.uv.map_or([0.0, 0.0], |i| {
                        let [u, v] = attributes.uvs[i as usize];
                        [u, 1.0 - v]
                    });
                    self.mesh.has_uvs |= corner.uv.is_some();
                    self.mesh.vertices.push(Vertex {
                        position: attributes.positions[corner.position as usize].to_array(),
                        normal: normal.to_array(),
                        uv,
                    });
                    (self.mesh.vertices.len() - 1) as u32
                })
            })
            .collect();
        for i in 1..indices.len() - 1 {
            self.mesh
                .indices
                .extend([indices[0], indices[i], indices[i + 1]]);
        }
        if repaired_normal {
            FaceOutcome::NormalRepaired
        } else {
            FaceOutcome::Added
        }
    }
}

/// The polygon's unit normal by Newell's method, in f64 about the first vertex so huge
/// coordinates do not cancel; `None` when the polygon has no area.
fn newell_normal(polygon: &[Vec3]) -> Option<Vec3> {
    let origin = polygon.first()?.as_dvec3();
    let mut sum = DVec3::ZERO;
    for (i, current) in polygon.iter().enumerate() {
        let a = current.as_dvec3() - origin;
        let b = polygon[(i + 1) % polygon.len()].as_dvec3() - origin;
        sum += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    let length = sum.length();
    (length.is_finite() && length > 0.0).then(|| (sum / length).as_vec3())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newell_normal_handles_concave_and_huge_polygons() {
        let concave = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, 0.5, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        assert_eq!(newell_normal(&concave), Some(Vec3::Z));
        let huge = [
            Vec3::new(1e7, 1e7, 0.0),
            Vec3::new(1e7 + 1.0, 1e7, 0.0),
            Vec3::new(1e7, 1e7 + 1.0, 0.0),
        ];
        assert_eq!(newell_normal(&huge), Some(Vec3::Z));
        let collinear = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        assert_eq!(newell_normal(&collinear), None);
    }
}
