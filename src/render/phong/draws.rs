//! A pass's draw calls, worked out when what they draw changes and kept otherwise: one indexed
//! draw per batch and kind of element its mesh has (triangles, segments, points), from the mesh
//! arena, every batch's segments and points after all the opaque triangles so each pipeline is
//! bound once, and last the blended parts' triangles, far parts first. Where the device takes indirect draws that name their first instance, each run of
//! batches sharing pipeline and maps is one multi-draw, its arguments in a buffer; elsewhere
//! each batch is a direct draw with its instances bound at their offset.

use std::ops::Range;

use wgpu::util::DrawIndexedIndirectArgs;

use super::arena::{GpuMesh, IndexRun, MeshArena};
use super::draw_list::BatchKey;
use super::pipelines::{Coverage, Sides, Variant};
use crate::core::material::Maps;
use crate::render::Gpu;

const ARGS_BYTES: u64 = std::mem::size_of::<DrawIndexedIndirectArgs>() as u64;
const INSTANCE_BYTES: u64 = std::mem::size_of::<crate::render::gpu_types::InstanceRaw>() as u64;

/// Batches next to each other that bind the same pipeline and maps.
pub(super) struct DrawGroup {
    pub variant: Variant,
    pub sides: Sides,
    pub coverage: Coverage,
    pub maps: Option<Maps<u32>>,
    /// Its draws in [`DrawCalls`]' arguments.
    draws: Range<u32>,
}

/// What a draw binds: the pipeline's variant, faces and coverage, and the maps.
pub(super) type Look = (Variant, Sides, Coverage, Option<Maps<u32>>);

/// What a draw of the `variant` elements of a batch keyed `key`, showing `sides`, binds: its
/// triangles take the batch's faces, coverage and maps; its segments and points bind no maps,
/// have no back to leave out, and are opaque.
pub(super) fn look(variant: Variant, sides: Sides, key: &BatchKey) -> Look {
    if variant.draws_triangles() {
        (variant, sides, key.coverage, key.maps)
    } else {
        (variant, Sides::Both, Coverage::default(), None)
    }
}

impl DrawGroup {
    fn look(&self) -> Look {
        (self.variant, self.sides, self.coverage, self.maps)
    }
}

/// Which of its meshes' elements a pass draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Elements {
    /// What casts shadows.
    Triangles,
    /// Triangles, segments and points.
    All,
}

/// What drawing `mesh` as `variant` draws: its triangles so, then its segments and points with
/// their pipelines, which read the colour buffer where the mesh has colours. A run may be empty.
pub(super) fn element_runs(variant: Variant, mesh: &GpuMesh) -> [(Variant, IndexRun); 3] {
    let colored = mesh.colored;
    [
        (variant, mesh.triangles),
        (Variant::Lines { colored }, mesh.lines),
        (Variant::Points { colored }, mesh.points),
    ]
}

#[derive(Default)]
pub(super) struct DrawCalls {
    /// Each drawn batch's draw, in batch order.
    args: Vec<DrawIndexedIndirectArgs>,
    pub groups: Vec<DrawGroup>,
    /// `args` on the GPU, for multi-draws.
    indirect: Option<wgpu::Buffer>,
    /// What the calls were worked out from: see [`Self::is_current`].
    made_for: Option<(u64, u64)>,
}

impl DrawCalls {
    /// Whether the calls were worked out from what `made_for` counts: the instances' version
    /// and the arena's generation.
    pub fn is_current(&self, made_for: (u64, u64)) -> bool {
        self.made_for == Some(made_for)
    }

    /// Works the calls out again: a draw for each of `batches` (its key, the faces it shows and
    /// its run of the instance buffer) that has instances and a mesh in `arena`, of each of the
    /// mesh's `elements`, then one for each of `blended` (the blended batches' triangles, an
    /// instance and a side at a time, in the order they are to be drawn). Returns the buffers
    /// made.
    pub fn rebuild(
        &mut self,
        gpu: &Gpu,
        multi_draw: bool,
        (batches, blended): (
            impl Iterator<Item = (BatchKey, Sides, Range<u32>)>,
            impl Iterator<Item = (BatchKey, Sides, Range<u32>)>,
        ),
        arena: &MeshArena,
        elements: Elements,
        made_for: (u64, u64),
    ) -> u64 {
        self.made_for = Some(made_for);
        self.args.clear();
        self.groups.clear();
        let with_mesh = |(key, sides, run): (BatchKey, Sides, Range<u32>)| {
            let mesh = arena.get(key.mesh).filter(|_| !run.is_empty())?;
            Some((key, sides, run, mesh))
        };
        let drawn: Vec<(BatchKey, Sides, Range<u32>, &GpuMesh)> =
            batches.filter_map(with_mesh).collect();
        let kinds = if elements == Elements::All { 3 } else { 1 };
        for kind in 0..kinds {
            for (key, sides, run, mesh) in &drawn {
                let (variant, indices) = element_runs(key.variant, mesh)[kind];
                // A blended batch's triangles come in `blended`.
                if kind == 0 && key.coverage.blended {
                    continue;
                }
                let look = look(variant, *sides, key);
                self.push(look, mesh.base_vertex, indices, run.clone());
            }
        }
        for (key, sides, run, mesh) in blended.filter_map(with_mesh) {
            let look = look(key.variant, sides, &key);
            self.push(look, mesh.base_vertex, mesh.triangles, run);
        }
        if !multi_draw {
            // `record` draws directly only while there is no argument buffer.
            self.indirect = None;
            return 0;
        }
        let bytes: Vec<u8> = self
            .args
            .iter()
            .flat_map(|a| a.as_bytes())
            .copied()
            .collect();
        gpu.grow_and_write(
            &mut self.indirect,
            "draw arguments",
            wgpu::BufferUsages::INDIRECT,
            &bytes,
        )
    }

    /// Adds a draw of `indices` for the instances `run`, to the last group where it binds the
    /// same pipeline and maps (`look`).
    fn push(&mut self, look: Look, base_vertex: i32, indices: IndexRun, run: Range<u32>) {
        if indices.count == 0 {
            return;
        }
        let at = self.args.len() as u32;
        match self.groups.last_mut() {
            Some(group) if group.look() == look => group.draws.end = at + 1,
            _ => {
                let (variant, sides, coverage, maps) = look;
                self.groups.push(DrawGroup {
                    variant,
                    sides,
                    coverage,
                    maps,
                    draws: at..at + 1,
                });
            }
        }
        self.args.push(DrawIndexedIndirectArgs {
            index_count: indices.count,
            instance_count: run.len() as u32,
            first_index: indices.first,
            base_vertex,
            first_instance: run.start,
        });
    }

    /// How many instances the opaque groups drawing `sides` hold (a blended instance is drawn a
    /// side at a time).
    pub fn instances_showing(&self, sides: Sides) -> usize {
        self.groups
            .iter()
            .filter(|group| group.sides == sides && !group.coverage.blended)
            .flat_map(|group| &self.args[group.draws.start as usize..group.draws.end as usize])
            .map(|draw| draw.instance_count as usize)
            .sum()
    }

    /// Records `group`'s draws of the bound pipeline and maps, their instances from
    /// `instances`; returns the calls made. The arena's buffers must be bound.
    pub fn record(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        group: &DrawGroup,
        instances: &wgpu::Buffer,
    ) -> usize {
        if let Some(indirect) = &self.indirect {
            pass.multi_draw_indexed_indirect(
                indirect,
                u64::from(group.draws.start) * ARGS_BYTES,
                group.draws.len() as u32,
            );
            return 1;
        }
        let draws = &self.args[group.draws.start as usize..group.draws.end as usize];
        for draw in draws {
            // Bound at the run's offset rather than named by first instance, which not every
            // adapter offers.
            let first = u64::from(draw.first_instance) * INSTANCE_BYTES;
            let end = first + u64::from(draw.instance_count) * INSTANCE_BYTES;
            pass.set_vertex_buffer(1, instances.slice(first..end));
            pass.draw_indexed(
                draw.first_index..draw.first_index + draw.index_count,
                draw.base_vertex,
                0..draw.instance_count,
            );
        }
        draws.len()
    }

    /// Binds what every draw reads: the arena's buffers, and for multi-draws the instances
    /// whole (each draw names its first). `false` where the arena holds no buffers yet: there
    /// is nothing to draw.
    pub fn bind<'a>(
        &self,
        pass: &mut wgpu::RenderPass<'a>,
        arena: &'a MeshArena,
        instances: &'a wgpu::Buffer,
    ) -> bool {
        let Some(buffers) = &arena.buffers else {
            return false;
        };
        pass.set_vertex_buffer(0, buffers.vertices.slice(..));
        if let Some((colors, _)) = &buffers.colors {
            pass.set_vertex_buffer(2, colors.slice(..));
        }
        if let Some(tangents) = &buffers.tangents {
            pass.set_vertex_buffer(3, tangents.slice(..));
        }
        pass.set_index_buffer(buffers.indices.slice(..), wgpu::IndexFormat::Uint32);
        if self.indirect.is_some() {
            pass.set_vertex_buffer(1, instances.slice(..));
        }
        true
    }
}
