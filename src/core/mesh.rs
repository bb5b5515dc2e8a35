//! Meshes as plain CPU data, ready to copy into a vertex buffer: triangles, and the line
//! segments and points an OBJ file's `l` and `p` elements draw.

use std::collections::HashMap;

use glam::Vec3;

/// One mesh vertex. `#[repr(C)]` so the renderer can hand the slice to the GPU as it is; the
/// matching vertex layout lives in `render::phong`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    /// Unit length, always: the loader replaces missing, zero or NaN normals.
    pub normal: [f32; 3],
    /// Texture coordinates with v pointing down the image (OBJ's v is flipped on load).
    pub uv: [f32; 2],
}

/// An indexed triangle list, with line segments and points over the same vertices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub vertices: Vec<Vertex>,
    /// A colour per vertex (`v x y z r g b`), as written: it multiplies the ambient and diffuse
    /// colour. Empty for a mesh without colours, which then costs nothing for them.
    pub colors: Vec<[f32; 3]>,
    /// A MikkTSpace tangent per vertex (xyz, and in w the sign the bitangent takes, as
    /// `sign · normal × tangent`), made only for the parts with a normal map (see
    /// `core::tangents`); empty for every other mesh.
    pub tangents: Vec<[f32; 4]>,
    /// The triangles, three vertex indices each.
    pub indices: Vec<u32>,
    /// Line segments, two vertex indices each: drawn one pixel wide, unlit. Their vertices'
    /// normals are a placeholder.
    pub lines: Vec<u32>,
    /// Points, one vertex index each: drawn as small squares on screen, unlit.
    pub points: Vec<u32>,
    /// Whether any vertex carries real texture coordinates.
    pub has_uvs: bool,
}

/// The eight corners of the box `lo..hi`.
pub fn box_corners(lo: glam::DVec3, hi: glam::DVec3) -> [glam::DVec3; 8] {
    std::array::from_fn(|i| {
        let pick = |bit: usize, a: f64, b: f64| if i & bit == 0 { a } else { b };
        glam::DVec3::new(
            pick(1, lo.x, hi.x),
            pick(2, lo.y, hi.y),
            pick(4, lo.z, hi.z),
        )
    })
}

/// Axis-aligned bounds of the box `lo..hi` after `model`, from its eight corners, in f64.
pub fn box_under(lo: Vec3, hi: Vec3, model: glam::DMat4) -> (glam::DVec3, glam::DVec3) {
    box_corners(lo.as_dvec3(), hi.as_dvec3())
        .map(|corner| model.transform_point3(corner))
        .iter()
        .fold(
            (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY),
            |(lo, hi), &p| (lo.min(p), hi.max(p)),
        )
}

impl MeshData {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    pub fn line_count(&self) -> usize {
        self.lines.len() / 2
    }

    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// Whether it has no triangle, segment or point.
    pub fn draws_nothing(&self) -> bool {
        self.indices.is_empty() && self.lines.is_empty() && self.points.is_empty()
    }

    /// Makes vertices that are the same in every bit (position, normal, uv, colour, tangent) one,
    /// keeping the first of each in its order: what smoothing leaves, a vertex per face corner
    /// that agrees with its neighbours', becomes about a vertex per position. Draws the same
    /// triangles.
    pub fn weld(&mut self) {
        let bits = |k: usize| -> ([u32; 8], [u32; 3], [u32; 4]) {
            let color = self.colors.get(k).map_or([0; 3], |c| bytemuck::cast(*c));
            let tangent = self.tangents.get(k).map_or([0; 4], |t| bytemuck::cast(*t));
            (bytemuck::cast(self.vertices[k]), color, tangent)
        };
        let hasher = foldhash::fast::FixedState::default();
        let hash = |k: usize| std::hash::BuildHasher::hash_one(&hasher, bits(k));
        // The table holds only the index of each vertex kept, and grows with them: a mesh of
        // 3e7 corners that weld to 3 vertices needs 3 slots, not 3e7 keys of 44 bytes (3.3 GB).
        let mut first_of = hashbrown::HashTable::<u32>::new();
        let mut became = Vec::with_capacity(self.vertices.len());
        let mut kept: Vec<u32> = Vec::new();
        for k in 0..self.vertices.len() {
            let index = *first_of
                .entry(
                    hash(k),
                    |&kept_at| bits(kept[kept_at as usize] as usize) == bits(k),
                    |&kept_at| hash(kept[kept_at as usize] as usize),
                )
                .or_insert_with(|| {
                    kept.push(k as u32);
                    kept.len() as u32 - 1
                })
                .get();
            became.push(index);
        }
        if kept.len() == self.vertices.len() {
            return;
        }
        for index in (self.indices.iter_mut())
            .chain(&mut self.lines)
            .chain(&mut self.points)
        {
            *index = became[*index as usize];
        }
        self.vertices = kept.iter().map(|&k| self.vertices[k as usize]).collect();
        if !self.colors.is_empty() {
            self.colors = kept.iter().map(|&k| self.colors[k as usize]).collect();
        }
        if !self.tangents.is_empty() {
            self.tangents = kept.iter().map(|&k| self.tangents[k as usize]).collect();
        }
    }

    /// Whether the mesh is solid: closed (every edge, by position, runs along exactly two
    /// triangles, once each way) and each of its connected pieces wound outward (enclosing a
    /// positive volume). Seen from outside, a solid's back faces all lie behind its front
    /// ones, so the renderer may leave them out; a mesh with a hole, a stray or flipped face,
    /// an inside-out piece or a doubled face is not solid and is drawn two-sided.
    pub fn is_solid(&self) -> bool {
        // Every edge of a closed mesh is two of its triangles' 3T sides, so T is even: half of
        // the open meshes are told apart here, before the weld that costs the most.
        let triangles = self.indices.len() / 3;
        if triangles == 0 || !self.indices.len().is_multiple_of(3) || triangles % 2 == 1 {
            return false;
        }
        // Corners at one position are one point, whatever their normals or texture coordinates.
        let mut point_of: HashMap<[u32; 3], u32, foldhash::fast::FixedState> =
            HashMap::with_capacity_and_hasher(self.vertices.len(), Default::default());
        let points: Vec<u32> = self
            .vertices
            .iter()
            .map(|v| {
                let next = point_of.len() as u32;
                *point_of.entry(bytemuck::cast(v.position)).or_insert(next)
            })
            .collect();
        let corners = |t: &[u32]| [t[0], t[1], t[2]].map(|i| points[i as usize]);
        let mut edges = Vec::with_capacity(self.indices.len());
        for triangle in self.indices.chunks_exact(3) {
            let [a, b, c] = corners(triangle);
            if a == b || b == c || c == a {
                return false;
            }
            edges.extend(
                [(a, b), (b, c), (c, a)].map(|(from, to)| u64::from(from) << 32 | u64::from(to)),
            );
        }
        edges.sort_unstable();
        let each_once_each_way = edges.windows(2).all(|pair| pair[0] != pair[1])
            && edges
                .iter()
                .all(|&edge| edges.binary_search(&edge.rotate_left(32)).is_ok());
        if !each_once_each_way {
            return false;
        }
        // The pieces, as sets of points joined by triangles, and the volume each encloses
        // (six times it, about the first vertex to keep the products small).
        let mut pieces = Pieces((0..point_of.len() as u32).collect());
        for triangle in self.indices.chunks_exact(3) {
            let [a, b, c] = corners(triangle);
            pieces.join(a, b);
            pieces.join(a, c);
        }
        let origin = glam::DVec3::from(glam::Vec3::from(self.vertices[0].position));
        let at = |i: u32| {
            glam::DVec3::from(glam::Vec3::from(self.vertices[i as usize].position)) - origin
        };
        let mut volume = vec![0.0f64; point_of.len()];
        for triangle in self.indices.chunks_exact(3) {
            let [a, b, c] = [triangle[0], triangle[1], triangle[2]].map(at);
            volume[pieces.root(points[triangle[0] as usize]) as usize] += a.dot(b.cross(c));
        }
        self.indices
            .chunks_exact(3)
            .all(|triangle| volume[pieces.root(points[triangle[0] as usize]) as usize] > 0.0)
    }

    /// The colour of vertex `k`: white where the mesh has none.
    pub fn color(&self, k: usize) -> [f32; 3] {
        self.colors.get(k).copied().unwrap_or([1.0; 3])
    }

    /// The size of the vertex buffer this mesh needs.
    pub fn vertex_bytes(&self) -> u64 {
        (self.vertices.len() * std::mem::size_of::<Vertex>()) as u64
    }

    /// The size of the index buffer this mesh needs.
    pub fn index_bytes(&self) -> u64 {
        (self.indices.len() * std::mem::size_of::<u32>()) as u64
    }

    /// The larger of its two buffers: what must fit in one of the device's buffers.
    pub fn largest_buffer_bytes(&self) -> u64 {
        self.vertex_bytes().max(self.index_bytes())
    }

    /// Axis-aligned bounds of the vertices, `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.vertices.iter().fold(None, |bounds, v| {
            let p = Vec3::from(v.position);
            Some(match bounds {
                None => (p, p),
                Some((lo, hi)) => (lo.min(p), hi.max(p)),
            })
        })
    }

    /// Axis-aligned bounds of the vertices after `model`, from the eight corners of the local
    /// bounds, in f64.
    pub fn bounds_under(&self, model: glam::DMat4) -> Option<(glam::DVec3, glam::DVec3)> {
        let (lo, hi) = self.bounds()?;
        Some(box_under(lo, hi, model))
    }

    /// A unit cube centred on the origin with outward face normals: the light marker.
    pub fn cube(half_extent: f32) -> Self {
        let mut mesh = MeshData::default();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let mut normal = [0.0; 3];
                normal[axis] = sign;
                let (u_axis, v_axis) = ((axis + 1) % 3, (axis + 2) % 3);
                let base = mesh.vertices.len() as u32;
                for (du, dv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    let mut position = [0.0; 3];
                    position[axis] = sign * half_extent;
                    position[u_axis] = du * half_extent;
                    position[v_axis] = dv * half_extent * sign;
                    mesh.vertices.push(Vertex {
                        position,
                        normal,
                        uv: [(du + 1.0) / 2.0, (dv + 1.0) / 2.0],
                    });
                }
                mesh.indices
                    .extend([0, 1, 2, 0, 2, 3].into_iter().map(|i| base + i));
            }
        }
        mesh
    }
}

/// Disjoint sets of points (union-find): each set's root is the point it is known by.
struct Pieces(Vec<u32>);

impl Pieces {
    fn root(&mut self, mut point: u32) -> u32 {
        while self.0[point as usize] != point {
            let parent = self.0[point as usize];
            self.0[point as usize] = self.0[parent as usize];
            point = parent;
        }
        point
    }

    fn join(&mut self, a: u32, b: u32) {
        let (a, b) = (self.root(a), self.root(b));
        self.0[a.max(b) as usize] = a.min(b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_winding_matches_its_normals() {
        let cube = MeshData::cube(0.5);
        assert_eq!(cube.triangle_count(), 12);
        for triangle in cube.indices.chunks(3) {
            let [a, b, c] =
                [0, 1, 2].map(|i| Vec3::from(cube.vertices[triangle[i] as usize].position));
            let geometric = (b - a).cross(c - a).normalize();
            let stored = Vec3::from(cube.vertices[triangle[0] as usize].normal);
            assert!(geometric.dot(stored) > 0.999, "{geometric} vs {stored}");
        }
        assert_eq!(cube.bounds(), Some((Vec3::splat(-0.5), Vec3::splat(0.5))));
    }

    /// `mesh` with its triangles wound the other way, from `first` on.
    fn flipped_from(mut mesh: MeshData, first: usize) -> MeshData {
        for triangle in mesh.indices[first..].chunks_exact_mut(3) {
            triangle.swap(1, 2);
        }
        mesh
    }

    /// `a` and `b` as one mesh, `b` moved along x by `dx`.
    fn beside(a: &MeshData, b: &MeshData, dx: f32) -> MeshData {
        let mut both = a.clone();
        let base = both.vertices.len() as u32;
        both.vertices.extend(b.vertices.iter().map(|v| Vertex {
            position: [v.position[0] + dx, v.position[1], v.position[2]],
            ..*v
        }));
        both.indices.extend(b.indices.iter().map(|i| base + i));
        both
    }

    #[test]
    fn a_closed_outward_mesh_is_solid_and_a_hole_a_flipped_face_or_an_inside_out_piece_is_not() {
        let cube = MeshData::cube(0.5);
        assert!(
            cube.is_solid(),
            "the cube, each face with vertices of its own"
        );
        let mut holed = cube.clone();
        holed.indices.truncate(30);
        assert!(!holed.is_solid(), "a face gone");
        assert!(
            !flipped_from(cube.clone(), 30).is_solid(),
            "a face wound inward"
        );
        let inside_out = flipped_from(cube.clone(), 0);
        assert!(!inside_out.is_solid(), "every face wound inward");
        assert!(beside(&cube, &cube, 3.0).is_solid(), "two cubes apart");
        assert!(
            !beside(&cube, &inside_out, 3.0).is_solid(),
            "a second piece inside out: its volume is negative, the sum's is not"
        );
        let mut doubled = cube.clone();
        doubled.indices.truncate(6);
        let back = flipped_from(doubled.clone(), 0).indices;
        doubled.indices.extend(back);
        assert!(
            !doubled.is_solid(),
            "one face both ways: closed, but encloses nothing"
        );
        let mut stray = cube.clone();
        stray.indices.extend_from_slice(&cube.indices[..3]);
        assert!(
            !stray.is_solid(),
            "a triangle twice: three faces along an edge"
        );
    }
}
