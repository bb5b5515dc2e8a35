//! The draw list: every entity with a slot sorted into batches, the instances of one draw,
//! that share pipeline, coverage, maps and mesh. Built when entities join, leave or change mesh
//! or maps, kept otherwise; what of it the camera sees is `culling`'s.

use bevy_ecs::prelude::*;

use super::PhongRenderer;
use super::pipelines::{Coverage, Sides, Variant};
use crate::core::material::Maps;
use crate::ecs::components::{LightMarker, MeshId, Surface};

/// How many triangles of solid meshes make up for building the one-sided pipeline beside the
/// two-sided one, where other meshes need that. On lavapipe the pipeline costs 0.13-0.15 s once,
/// and leaving out the back half of 106,668 triangles (10,000 cubes, 800x600, 4x MSAA) saved
/// 25-35 ms a frame: a viewer gains it back within a few frames. A scene of solids alone draws
/// with the one-sided pipeline only.
const FRONT_ONLY_WORTH_A_PIPELINE: usize = 100_000;

/// What entities must share to be drawn as instances of one draw, in the order batches are
/// drawn: the blended ones last, the rest by pipeline, then maps, so binds change least.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct BatchKey {
    pub coverage: Coverage,
    pub variant: Variant,
    /// Its mesh is solid: drawn front faces only while every instance is seen from outside.
    pub solid: bool,
    pub maps: Option<Maps<u32>>,
    /// A light's marker casts no shadow: it would hide its own light. Nor does a blended or
    /// cut-out part: the shadow pass draws whole triangles, opaque.
    pub casts_shadows: bool,
    pub mesh: u32,
}

/// One instanced draw: `instances` indexes the instance buffer.
pub(super) struct Batch {
    pub key: BatchKey,
    pub instances: std::ops::Range<u32>,
}

/// The frame's draws, built when they change.
pub(super) struct DrawList {
    pub batches: Vec<Batch>,
    /// Entities joined, left or changed mesh or maps since the list was built.
    pub stale: bool,
    /// Every batch's instances, each an entity's slot, in batch order.
    pub slots: Vec<u32>,
    /// Whether its solid batches draw front faces only while seen from outside: see
    /// [`FRONT_ONLY_WORTH_A_PIPELINE`].
    pub one_sided: bool,
}

impl DrawList {
    /// The faces `batch` shows while every instance of it in view is seen from outside.
    pub fn sides_from_outside(&self, batch: &Batch) -> Sides {
        if self.one_sided && batch.key.solid {
            Sides::Front
        } else {
            Sides::Both
        }
    }
}

impl PhongRenderer {
    /// Builds the draw list again where entities joined, left or changed mesh or maps: every
    /// entity with a slot, sorted into batches; the instance buffers follow in `cull` and
    /// `draw_shadows`.
    pub(super) fn update_draw_list(&mut self, world: &mut World) {
        if !self.draw_list.stale && !self.objects.membership_changed {
            return;
        }
        self.draw_list.stale = false;
        self.objects.membership_changed = false;
        self.stats.draw_lists += 1;
        let mut entries: Vec<(BatchKey, u32)> = world
            .query::<(Entity, &MeshId, &Surface, Has<LightMarker>)>()
            .iter(world)
            .filter_map(|(entity, mesh, surface, marker)| {
                let slot = self.objects.slot_of.get(entity)?;
                // Maps are for triangles: segments and points alone take none.
                let triangles = self
                    .meshes
                    .get(mesh.0)
                    .is_some_and(|m| m.triangles.count > 0);
                let colored = triangles && self.meshes.has_colors(mesh.0);
                let maps = (triangles && (colored || !surface.maps.is_empty()))
                    .then(|| surface.maps.map(|_, t| Some(t.0)));
                let normal_mapped = maps.is_some_and(|maps| maps.normal.is_some())
                    && self.meshes.has_tangents(mesh.0);
                let variant = match (normal_mapped, colored, maps.is_some()) {
                    (true, _, _) => Variant::NormalMapped { colored },
                    (false, true, _) => Variant::Colored,
                    (false, false, true) => Variant::Textured,
                    (false, false, false) => Variant::Untextured,
                };
                let coverage = Coverage {
                    blended: triangles && surface.material.is_blended(),
                    cut_out: maps.is_some_and(|maps| maps.alpha.is_some()),
                };
                let key = BatchKey {
                    coverage,
                    variant,
                    solid: self.meshes.is_solid(mesh.0),
                    maps,
                    casts_shadows: !marker && coverage == Coverage::default(),
                    mesh: mesh.0,
                };
                Some((key, slot))
            })
            .collect();
        entries.sort_unstable_by_key(|&(key, slot)| (key, slot));
        let mut batches = Vec::new();
        let mut start = 0;
        for run in entries.chunk_by(|a, b| a.0 == b.0) {
            let end = start + run.len() as u32;
            batches.push(Batch {
                key: run[0].0,
                instances: start..end,
            });
            start = end;
        }
        let triangles = |batch: &Batch| {
            let per_instance = self
                .meshes
                .get(batch.key.mesh)
                .map_or(0, |m| m.triangles.count / 3);
            batch.instances.len() * per_instance as usize
        };
        let solid_triangles: usize = (batches.iter().filter(|b| b.key.solid))
            .map(triangles)
            .sum();
        self.draw_list.one_sided =
            batches.iter().all(|b| b.key.solid) || solid_triangles >= FRONT_ONLY_WORTH_A_PIPELINE;
        self.draw_list.batches = batches;
        self.draw_list.slots = entries.iter().map(|&(_, slot)| slot).collect();
    }
}
