//! Every mesh of the scene in one vertex buffer and one index buffer, each mesh a range of them:
//! a frame binds the two once, and the draws that share a pipeline and maps reach the GPU as one
//! multi-draw however many meshes they draw.
//!
//! The arena is packed again whenever the scene's mesh list changes (a reload): the meshes it
//! already held are copied on the GPU into the new buffers, only new ones come from the CPU,
//! and no gap is left where a mesh went away.
//!
//! A mesh's triangles, segments and points lie one after another in the index buffer. A point
//! is drawn as a small square on screen, so its vertex is held four times, after the mesh's
//! own vertices, each copy with its corner in the texture coordinate (which nothing textures a
//! point with); the square's two triangles index them.
//!
//! Where a mesh has vertex colours, a third buffer holds a colour for every vertex of the arena
//! (white for meshes without), as lighting reads it in the scene's colour mode; a scene without
//! coloured meshes makes none. So with tangents: a fourth buffer, only where a normal-mapped
//! part's mesh has them.

use std::collections::HashMap;
use std::sync::Arc;

use glam::Vec3;

use crate::core::color::ColorMode;
use crate::core::mesh::{MeshData, Vertex};
use crate::render::Gpu;

const VERTEX_BYTES: u64 = std::mem::size_of::<Vertex>() as u64;
const INDEX_BYTES: u64 = std::mem::size_of::<u32>() as u64;
const COLOR_BYTES: u64 = std::mem::size_of::<[f32; 3]>() as u64;
const TANGENT_BYTES: u64 = std::mem::size_of::<[f32; 4]>() as u64;

/// A run of the index buffer.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct IndexRun {
    pub first: u32,
    pub count: u32,
}

/// Where one mesh lies in the arena.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct GpuMesh {
    /// Its first vertex: its indices count from there.
    pub base_vertex: i32,
    pub triangles: IndexRun,
    /// Two indices a segment.
    pub lines: IndexRun,
    /// Six indices a point: the two triangles of its square.
    pub points: IndexRun,
    /// The mesh's own bounds: what its entities' culling spheres and the shadow maps' fit are
    /// made from.
    pub bounds: Option<(Vec3, Vec3)>,
    /// Whether the mesh is solid ([`MeshData::is_solid`]): its draws may leave back faces out.
    pub solid: bool,
    /// Whether it has vertex colours, which its draws read from the colour buffer.
    pub colored: bool,
    /// Whether it has tangents, which its normal-mapped draws read from the tangent buffer.
    pub tangents: bool,
}

pub(super) struct ArenaBuffers {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    /// Where a mesh has vertex colours: one per vertex of the arena, in the colour mode kept beside
    /// it.
    pub colors: Option<(wgpu::Buffer, ColorMode)>,
    /// Where a mesh has tangents: one per vertex of the arena (zero for meshes without).
    pub tangents: Option<wgpu::Buffer>,
}

#[derive(Default)]
pub(super) struct MeshArena {
    /// `None` until a mesh with vertices is held.
    pub buffers: Option<ArenaBuffers>,
    /// The scene's meshes by position (as [`crate::ecs::components::MeshId`] numbers them),
    /// each with its range, `None` where the device could not take it.
    pub meshes: Vec<(Arc<MeshData>, Option<GpuMesh>)>,
    /// How many times the arena was packed: what is worked out from the meshes' places (the
    /// draws) or bounds (the entities' culling spheres) is worked out again when it moves on.
    pub generation: u64,
}

impl MeshArena {
    pub fn get(&self, mesh: u32) -> Option<&GpuMesh> {
        self.meshes.get(mesh as usize)?.1.as_ref()
    }

    /// Whether mesh `mesh` is held and solid.
    pub fn is_solid(&self, mesh: u32) -> bool {
        self.get(mesh).is_some_and(|place| place.solid)
    }

    /// Whether mesh `mesh` has vertex colours (and is drawn with them).
    pub fn has_colors(&self, mesh: u32) -> bool {
        self.get(mesh).is_some_and(|place| place.colored)
    }

    /// Whether mesh `mesh` has tangents, for a normal map.
    pub fn has_tangents(&self, mesh: u32) -> bool {
        self.get(mesh).is_some_and(|place| place.tangents)
    }

    /// Whether the arena holds vertex colours stored for another mode than `mode`.
    pub fn colors_not_in(&self, mode: ColorMode) -> bool {
        self.buffers
            .as_ref()
            .and_then(|buffers| buffers.colors.as_ref())
            .is_some_and(|(_, stored)| *stored != mode)
    }

    /// Holds exactly `wanted`, in its order: unchanged, or packed again; the vertex colours in
    /// `color_mode`. Returns how many meshes were written from the CPU; what the device refused
    /// goes to `problems`, and its meshes are not drawn.
    pub fn sync(
        &mut self,
        gpu: &Gpu,
        wanted: &[Arc<MeshData>],
        color_mode: ColorMode,
        problems: &mut Vec<String>,
    ) -> u64 {
        let unchanged = wanted.len() == self.meshes.len()
            && wanted
                .iter()
                .zip(&self.meshes)
                .all(|(mesh, (held, _))| Arc::ptr_eq(mesh, held));
        if unchanged {
            if let Some(buffers) = &mut self.buffers
                && let Some((colors, mode)) = &mut buffers.colors
                && *mode != color_mode
            {
                write_colors(gpu, colors, &self.meshes, color_mode);
                *mode = color_mode;
            }
            return 0;
        }
        let held: HashMap<*const MeshData, GpuMesh> = self
            .meshes
            .iter()
            .filter_map(|(mesh, place)| Some((Arc::as_ptr(mesh), (*place)?)))
            .collect();
        let limit = gpu.device.limits().max_buffer_size;
        let (places, vertex_count, index_count) = lay_out(wanted, &held, limit, problems);
        let old = self.buffers.take();
        self.generation += 1;
        self.meshes = wanted.iter().cloned().zip(places).collect();
        if vertex_count == 0 {
            return 0;
        }
        let made = gpu.scoped(|| {
            let buffers = ArenaBuffers {
                vertices: arena_buffer(
                    gpu,
                    "mesh vertices",
                    wgpu::BufferUsages::VERTEX,
                    vertex_count * VERTEX_BYTES,
                ),
                indices: arena_buffer(
                    gpu,
                    "mesh indices",
                    wgpu::BufferUsages::INDEX,
                    index_count * INDEX_BYTES,
                ),
                colors: self
                    .meshes
                    .iter()
                    .any(|(mesh, place)| place.is_some() && !mesh.colors.is_empty())
                    .then(|| {
                        let colors = arena_buffer(
                            gpu,
                            "mesh vertex colours",
                            wgpu::BufferUsages::VERTEX,
                            vertex_count * COLOR_BYTES,
                        );
                        write_colors(gpu, &colors, &self.meshes, color_mode);
                        (colors, color_mode)
                    }),
                tangents: self
                    .meshes
                    .iter()
                    .any(|(mesh, place)| place.is_some() && !mesh.tangents.is_empty())
                    .then(|| {
                        let tangents = arena_buffer(
                            gpu,
                            "mesh tangents",
                            wgpu::BufferUsages::VERTEX,
                            vertex_count * TANGENT_BYTES,
                        );
                        write_tangents(gpu, &tangents, &self.meshes);
                        tangents
                    }),
            };
            let written = self.fill(gpu, &buffers, &held, old.as_ref());
            (buffers, written)
        });
        match made {
            Ok((buffers, written)) => {
                self.buffers = Some(buffers);
                written
            }
            Err(e) => {
                problems.push(format!("the meshes could not be uploaded: {e}"));
                for (_, place) in &mut self.meshes {
                    *place = None;
                }
                0
            }
        }
    }

    /// Puts every placed mesh into `buffers`: copied from `old` on the GPU where it was held
    /// there, written from the CPU otherwise. Returns how many were written.
    fn fill(
        &self,
        gpu: &Gpu,
        buffers: &ArenaBuffers,
        held: &HashMap<*const MeshData, GpuMesh>,
        old: Option<&ArenaBuffers>,
    ) -> u64 {
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("mesh arena packing"),
            });
        let mut written = 0;
        for (mesh, place) in &self.meshes {
            let Some(place) = place else {
                continue;
            };
            let vertex_at = place.base_vertex as u64 * VERTEX_BYTES;
            let index_at = u64::from(place.triangles.first) * INDEX_BYTES;
            let (vertex_count, index_count) = held_counts(mesh);
            let vertex_bytes = vertex_count * VERTEX_BYTES;
            let index_bytes = index_count * INDEX_BYTES;
            match (held.get(&Arc::as_ptr(mesh)), old) {
                (Some(was), Some(old)) => {
                    let mut copy =
                        |from: &wgpu::Buffer, from_at, to: &wgpu::Buffer, to_at, bytes| {
                            if bytes > 0 {
                                encoder.copy_buffer_to_buffer(from, from_at, to, to_at, bytes);
                            }
                        };
                    copy(
                        &old.vertices,
                        was.base_vertex as u64 * VERTEX_BYTES,
                        &buffers.vertices,
                        vertex_at,
                        vertex_bytes,
                    );
                    copy(
                        &old.indices,
                        u64::from(was.triangles.first) * INDEX_BYTES,
                        &buffers.indices,
                        index_at,
                        index_bytes,
                    );
                }
                _ => {
                    let (corners, squares) = point_squares(mesh);
                    let corners_at = vertex_at + mesh.vertices.len() as u64 * VERTEX_BYTES;
                    let lines_at = index_at + mesh.indices.len() as u64 * INDEX_BYTES;
                    let squares_at = lines_at + mesh.lines.len() as u64 * INDEX_BYTES;
                    let writes: [(&wgpu::Buffer, u64, &[u8]); 5] = [
                        (
                            &buffers.vertices,
                            vertex_at,
                            bytemuck::cast_slice(&mesh.vertices),
                        ),
                        (
                            &buffers.vertices,
                            corners_at,
                            bytemuck::cast_slice(&corners),
                        ),
                        (
                            &buffers.indices,
                            index_at,
                            bytemuck::cast_slice(&mesh.indices),
                        ),
                        (
                            &buffers.indices,
                            lines_at,
                            bytemuck::cast_slice(&mesh.lines),
                        ),
                        (&buffers.indices, squares_at, bytemuck::cast_slice(&squares)),
                    ];
                    // wgpu passes over a write of no bytes.
                    for (buffer, at, bytes) in writes {
                        gpu.queue.write_buffer(buffer, at, bytes);
                    }
                    written += 1;
                }
            }
        }
        gpu.queue.submit([encoder.finish()]);
        written
    }
}

/// Writes every placed mesh's vertex colours into `colors` at its vertices' places, white for
/// a mesh without, as lighting in `mode` reads them: from the CPU, since a coloured scene's
/// colours are few beside its vertices and a change of mode decodes them all again.
fn write_colors(
    gpu: &Gpu,
    colors: &wgpu::Buffer,
    meshes: &[(Arc<MeshData>, Option<GpuMesh>)],
    mode: ColorMode,
) {
    write_per_vertex(gpu, colors, meshes, |mesh, k| {
        mode.linear(glam::Vec3::from(mesh.color(k))).to_array()
    });
}

/// Writes every placed mesh's tangents into `tangents` at its vertices' places, zero for a
/// mesh without (which no normal-mapped draw reads).
fn write_tangents(gpu: &Gpu, tangents: &wgpu::Buffer, meshes: &[(Arc<MeshData>, Option<GpuMesh>)]) {
    write_per_vertex(gpu, tangents, meshes, |mesh, k| {
        mesh.tangents.get(k).copied().unwrap_or([0.0; 4])
    });
}

/// Writes `value(mesh, k)` for every vertex the arena holds of each placed mesh, in its order:
/// the mesh's own vertices, then each point square's four corners, which take their point's.
fn write_per_vertex<T: bytemuck::Pod>(
    gpu: &Gpu,
    buffer: &wgpu::Buffer,
    meshes: &[(Arc<MeshData>, Option<GpuMesh>)],
    value: impl Fn(&MeshData, usize) -> T,
) {
    let mut all = Vec::new();
    for (mesh, place) in meshes {
        if place.is_some() {
            let corners = mesh.points.iter().flat_map(|&k| [k as usize; 4]);
            all.extend(
                (0..mesh.vertices.len())
                    .chain(corners)
                    .map(|k| value(mesh, k)),
            );
        }
    }
    gpu.queue
        .write_buffer(buffer, 0, bytemuck::cast_slice(&all));
}

/// Each mesh's place, one after another, and the vertices and indices of all of them; a mesh
/// that does not fit in one buffer of `limit` bytes, alone or after those before it, gets
/// none (said in `problems`).
fn lay_out(
    wanted: &[Arc<MeshData>],
    held: &HashMap<*const MeshData, GpuMesh>,
    limit: u64,
    problems: &mut Vec<String>,
) -> (Vec<Option<GpuMesh>>, u64, u64) {
    let (mut vertex_count, mut index_count) = (0u64, 0u64);
    let places = wanted
        .iter()
        .map(|mesh| {
            let (vertices, indices) = held_counts(mesh);
            let needed = (vertices * VERTEX_BYTES).max(indices * INDEX_BYTES);
            if needed > limit {
                problems.push(format!(
                    "a mesh of {vertices} vertices needs a {needed}-byte buffer, more than the {limit} bytes the device holds in one; it is not drawn"
                ));
                return None;
            }
            let fits = (vertex_count + vertices) * VERTEX_BYTES <= limit
                && (index_count + indices) * INDEX_BYTES <= limit
                && vertex_count + vertices <= i32::MAX as u64
                && index_count + indices <= u64::from(u32::MAX);
            if !fits {
                problems.push(format!(
                    "the scene's meshes need more than the {limit} bytes one buffer of the device holds; a mesh of {vertices} vertices past them is not drawn"
                ));
                return None;
            }
            let was = held.get(&Arc::as_ptr(mesh));
            let run = |first: usize, count: usize| IndexRun {
                first: (index_count as usize + first) as u32,
                count: count as u32,
            };
            let (triangles, lines) = (mesh.indices.len(), mesh.lines.len());
            let place = GpuMesh {
                base_vertex: vertex_count as i32,
                triangles: run(0, triangles),
                lines: run(triangles, lines),
                points: run(triangles + lines, 6 * mesh.points.len()),
                bounds: was.map_or_else(|| mesh.bounds(), |was| was.bounds),
                solid: was.map_or_else(|| mesh.is_solid(), |was| was.solid),
                colored: !mesh.colors.is_empty(),
                tangents: !mesh.tangents.is_empty(),
            };
            vertex_count += vertices;
            index_count += indices;
            Some(place)
        })
        .collect();
    (places, vertex_count, index_count)
}

/// How many vertices and indices `mesh` takes in the arena: its own, and for each point four
/// corners and the six indices of their square.
fn held_counts(mesh: &MeshData) -> (u64, u64) {
    let points = mesh.points.len() as u64;
    (
        mesh.vertices.len() as u64 + 4 * points,
        (mesh.indices.len() + mesh.lines.len()) as u64 + 6 * points,
    )
}

/// The corners of `mesh`'s point squares, which follow its vertices, and the indices of their
/// triangles (counted, as the mesh's own, from its first vertex). A corner is its point's vertex
/// with the corner's side, ±1 across and up, where the texture coordinate goes.
fn point_squares(mesh: &MeshData) -> (Vec<Vertex>, Vec<u32>) {
    const SIDES: [[f32; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let corners = (mesh.points.iter())
        .flat_map(|&k| {
            SIDES.map(|uv| Vertex {
                uv,
                ..mesh.vertices[k as usize]
            })
        })
        .collect();
    let first = mesh.vertices.len() as u32;
    let squares = (0..mesh.points.len() as u32)
        .flat_map(|k| [0, 1, 2, 0, 2, 3].map(|corner| first + 4 * k + corner))
        .collect();
    (corners, squares)
}

fn arena_buffer(gpu: &Gpu, label: &str, usage: wgpu::BufferUsages, bytes: u64) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        // At least one index's worth: meshes with vertices but no indices still make a valid
        // index buffer.
        size: bytes.max(INDEX_BYTES),
        usage: usage | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    })
}
