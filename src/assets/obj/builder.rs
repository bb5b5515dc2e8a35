//! Faces → one part's triangle mesh: polygons split into triangles (a fan where the fan lies
//! inside the polygon, ear clipping in the polygon's plane where it would not), normals from the
//! file or by Newell's method, and vertices shared where every attribute agrees. `l` and `p`
//! elements go into the same mesh's segments and points.

use std::collections::HashMap;

use earcut::Earcut;
use glam::{DVec3, Vec3};

use super::Corner;
use super::smooth::FlatCorner;
use crate::core::mesh::{MeshData, Vertex};

/// Where one face's normals come from.
#[derive(Clone, Copy, Debug)]
pub(super) struct NormalRule {
    /// Take the file's `vn` where a corner names one; otherwise every corner is flat.
    pub use_file: bool,
    /// Note the face's flat corners, in this smoothing group, to be smoothed later.
    pub smoothing_group: Option<u32>,
    /// Corners without a file normal share a vertex by position and texture coordinate (see
    /// `ReadOptions::unlit`).
    pub unlit: bool,
}

/// Splits faces into one run's mesh. Vertices with a normal from the file are shared where
/// position, texture coordinate and normal all agree; a face lit by its own normal gets vertices
/// of its own, which no other face could share, so they are not looked up at all.
#[derive(Default)]
pub(super) struct MeshBuilder {
    pub mesh: MeshData,
    /// (position, uv or [`NO_UV`], file normal) → vertex index.
    vertex_of: HashMap<(u32, u32, u32), u32, foldhash::fast::RandomState>,
    /// One face's corner positions and vertex indices, kept to spare an allocation per face.
    positions: Vec<Vec3>,
    indices: Vec<u32>,
    /// The corners lit by their face's normal, where the rule asked for them.
    pub flat_corners: Vec<FlatCorner>,
    /// Ear clipping's state and one polygon's corners in its plane, kept between faces.
    ear_clipping: EarClipping,
}

const NO_UV: u32 = u32::MAX;
/// The normal index of an unlit corner's vertex: any face's normal will do.
const UNLIT: u32 = u32::MAX;

pub(super) enum FaceOutcome {
    Added,
    NormalRepaired,
    NoArea,
}

impl MeshBuilder {
    /// Adds one polygon. Vertex indices cannot overflow u32: an OBJ file is at most 2 GiB (see
    /// `FileKind::max_bytes`) and every corner takes at least two bytes of it.
    pub fn add_face(&mut self, corners: &[Corner], rule: NormalRule) -> FaceOutcome {
        self.positions.clear();
        self.positions.extend(corners.iter().map(|c| c.position.1));
        let Some(face_normal) = newell_normal(&self.positions) else {
            return FaceOutcome::NoArea;
        };
        let mut repaired_normal = false;
        self.indices.clear();
        for corner in corners {
            let named = corner.normal.filter(|_| rule.use_file);
            let file_normal =
                named.filter(|(_, normal)| normal.is_finite() && normal.length_squared() > 0.0);
            repaired_normal |= named.is_some() && file_normal.is_none();
            let vertex = |normal: Vec3| Vertex {
                position: corner.position.1.to_array(),
                normal: normal.to_array(),
                uv: corner.uv.map_or([0.0, 0.0], |(_, [u, v])| [u, 1.0 - v]),
            };
            self.mesh.has_uvs |= corner.uv.is_some();
            let vertices = &mut self.mesh.vertices;
            // Shared by the file's normal, or where nothing will light it, by none.
            let shared = file_normal.or_else(|| rule.unlit.then_some((UNLIT, face_normal)));
            let index = match shared {
                Some((n, normal)) => {
                    let key = (corner.position.0, corner.uv.map_or(NO_UV, |(i, _)| i), n);
                    *self.vertex_of.entry(key).or_insert_with(|| {
                        vertices.push(vertex(normal.normalize()));
                        (vertices.len() - 1) as u32
                    })
                }
                None => {
                    vertices.push(vertex(face_normal));
                    let index = (vertices.len() - 1) as u32;
                    if let Some(group) = rule.smoothing_group {
                        self.flat_corners.push(FlatCorner {
                            vertex: index,
                            position: corner.position.0,
                            group,
                        });
                    }
                    index
                }
            };
            self.color_new_vertex(corner);
            self.indices.push(index);
        }
        let corners = &self.indices;
        if fan_lies_inside(&self.positions, face_normal) {
            for i in 1..corners.len() - 1 {
                self.mesh
                    .indices
                    .extend([corners[0], corners[i], corners[i + 1]]);
            }
        } else {
            self.ear_clipping.split(&self.positions, face_normal);
            let triangles = self.ear_clipping.triangles.iter();
            self.mesh
                .indices
                .extend(triangles.map(|&k| corners[k as usize]));
        }
        if repaired_normal {
            FaceOutcome::NormalRepaired
        } else {
            FaceOutcome::Added
        }
    }

    /// Adds an `l` element: a segment between each corner and the next.
    pub fn add_polyline(&mut self, corners: &[Corner]) {
        let first = self.mesh.vertices.len() as u32;
        self.add_unlit_vertices(corners);
        let last = self.mesh.vertices.len() as u32;
        self.mesh
            .lines
            .extend((first..last - 1).flat_map(|k| [k, k + 1]));
    }

    /// Adds a `p` element: a point at each corner.
    pub fn add_points(&mut self, corners: &[Corner]) {
        let first = self.mesh.vertices.len() as u32;
        self.add_unlit_vertices(corners);
        let last = self.mesh.vertices.len() as u32;
        self.mesh.points.extend(first..last);
    }

    /// A vertex for each corner of a line or point element: nothing lights or textures them,
    /// so their normal and texture coordinate are placeholders.
    fn add_unlit_vertices(&mut self, corners: &[Corner]) {
        for corner in corners {
            self.mesh.vertices.push(Vertex {
                position: corner.position.1.to_array(),
                normal: [0.0, 0.0, 1.0],
                uv: [0.0, 0.0],
            });
            self.color_new_vertex(corner);
        }
    }

    /// Gives the vertex just pushed, if it is new, its corner's colour. Colours are per
    /// position, so a shared vertex already has its own; vertices made before the file's first
    /// colour are white.
    fn color_new_vertex(&mut self, corner: &Corner) {
        let (vertices, colors) = (&self.mesh.vertices, &mut self.mesh.colors);
        if colors.len() < vertices.len() && (corner.color.is_some() || !colors.is_empty()) {
            colors.resize(vertices.len() - 1, [1.0; 3]);
            colors.push(corner.color.unwrap_or([1.0; 3]));
        }
    }
}

/// Whether every triangle of the fan from the first corner winds the polygon's way (faces the
/// side of its Newell normal), as for every convex polygon and every polygon the first corner
/// sees whole: then the fan covers exactly the polygon. A triangle is always its own fan.
fn fan_lies_inside(polygon: &[Vec3], normal: Vec3) -> bool {
    let origin = polygon[0].as_dvec3();
    let normal = normal.as_dvec3();
    polygon.len() == 3
        || polygon[1..].windows(2).all(|pair| {
            let (a, b) = (pair[0].as_dvec3() - origin, pair[1].as_dvec3() - origin);
            a.cross(b).dot(normal) >= 0.0
        })
}

/// Ear clipping (mapbox's earcut, through the `earcut` crate) of a polygon projected onto the
/// plane of its Newell normal: concave polygons, slightly non-planar ones, and a ring given as
/// one polygon whose outline runs out to its hole and back along a bridge edge, keeping the hole.
#[derive(Default)]
struct EarClipping {
    earcut: Earcut<f64>,
    in_plane: Vec<[f64; 2]>,
    /// Triples of corner numbers, each winding the polygon's way.
    triangles: Vec<u32>,
}

impl EarClipping {
    /// Fills `triangles`. Where earcut's triangles do not add up to the polygon's vector area
    /// (a polygon that crosses itself in its plane, which no triangulation covers), the polygon
    /// is fanned as before: the fan always covers its vector area.
    fn split(&mut self, polygon: &[Vec3], normal: Vec3) {
        let origin = polygon[0].as_dvec3();
        let at = |k: usize| polygon[k].as_dvec3() - origin;
        let normal = normal.as_dvec3();
        let (u, v) = normal.any_orthonormal_pair();
        let v = if u.cross(v).dot(normal) < 0.0 { -v } else { v };
        self.in_plane.clear();
        self.in_plane
            .extend((0..polygon.len()).map(|k| [at(k).dot(u), at(k).dot(v)]));
        self.earcut
            .earcut(self.in_plane.iter().copied(), &[], &mut self.triangles);
        // Twice the vector area of a triangle of corners.
        let spanned = |[a, b, c]: [usize; 3]| (at(b) - at(a)).cross(at(c) - at(a));
        let polygon_area: DVec3 = (1..polygon.len() - 1).map(|i| spanned([0, i, i + 1])).sum();
        let mut covered = DVec3::ZERO;
        for triangle in self.triangles.chunks_exact_mut(3) {
            let mut corners = [0, 1, 2].map(|k| triangle[k] as usize);
            if spanned(corners).dot(normal) < 0.0 {
                triangle.swap(1, 2);
                corners.swap(1, 2);
            }
            covered += spanned(corners);
        }
        let off = (covered - polygon_area).length();
        if self.triangles.is_empty() || off > 1e-6 * polygon_area.length() {
            self.triangles.clear();
            for i in 1..polygon.len() as u32 - 1 {
                self.triangles.extend([0, i, i + 1]);
            }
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
