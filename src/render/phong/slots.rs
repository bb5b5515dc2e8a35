//! Every drawn entity's slot: its instance record and bounding sphere, kept on the CPU and
//! found by entity, and the materials the records name, each once in a storage buffer with a
//! CPU copy. The upload systems (`uploads`) write the slots; the instance buffers draws read
//! (`instances`) are filled from them.

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};

use super::instances::MERGE_GAP;
use crate::core::transform::DrawMatrices;
use crate::ecs::components::Surface;
use crate::render::Gpu;
use crate::render::gpu_types::{InstanceRaw, MaterialRaw};

/// How many materials the material buffer starts with; it doubles as needed.
const INITIAL_MATERIAL_SLOTS: u64 = 16;

/// A storage buffer and the CPU copy it is sent from: written slot by slot on the CPU, sent in
/// contiguous runs, and grown (everything sent again) when a slot lies past its end. What the
/// materials are kept in.
struct Mirrored<T> {
    /// What the items are, for labels and messages: "materials".
    what: &'static str,
    buffer: wgpu::Buffer,
    /// Longer than the buffer after a slot past its end was written, until the next flush.
    items: Vec<T>,
    dirty: Vec<u32>,
}

impl<T: bytemuck::Pod> Mirrored<T> {
    fn new(device: &wgpu::Device, what: &'static str, slots: u64) -> Self {
        Self {
            what,
            buffer: storage_buffer(device, what, slots * std::mem::size_of::<T>() as u64),
            items: Vec::new(),
            dirty: Vec::new(),
        }
    }

    fn capacity(&self) -> usize {
        (self.buffer.size() / std::mem::size_of::<T>() as u64) as usize
    }

    fn set(&mut self, slot: u32, item: T) {
        let index = slot as usize;
        if index >= self.items.len() {
            self.items.resize(index + 1, T::zeroed());
        }
        self.items[index] = item;
        self.dirty.push(slot);
    }

    /// A buffer for every item, made where the one there is too small: doubling, but to no
    /// more than `most` items (what one binding may hold; more is an error).
    fn grow(&mut self, gpu: &Gpu, most: usize) -> Result<bool, String> {
        let what = self.what;
        if self.items.len() <= self.capacity() {
            return Ok(false);
        }
        if self.items.len() > most {
            return Err(format!(
                "{} {what} are more than the {most} one buffer binding of this device holds",
                self.items.len()
            ));
        }
        let slots = self
            .items
            .len()
            .next_power_of_two()
            .max(2 * self.capacity())
            .min(most);
        let size = (slots * std::mem::size_of::<T>()) as u64;
        self.buffer = gpu
            .scoped(|| storage_buffer(&gpu.device, what, size))
            .map_err(|e| format!("the buffer of {what} could not grow to {slots}: {e}"))?;
        self.dirty.clear();
        self.dirty.extend(0..self.items.len() as u32);
        Ok(true)
    }

    /// Sends what was set since the last send.
    fn send(&mut self, queue: &wgpu::Queue) {
        let size = std::mem::size_of::<T>();
        let send = |first: usize, last: usize| {
            queue.write_buffer(
                &self.buffer,
                (first * size) as u64,
                bytemuck::cast_slice(&self.items[first..=last]),
            );
        };
        if !self.dirty.is_empty() && self.dirty.len() >= self.items.len() {
            // Every slot, most likely (a slot set twice counts twice): one write, unsorted.
            send(0, self.items.len() - 1);
        } else {
            self.dirty.sort_unstable();
            self.dirty.dedup();
            for run in self.dirty.chunk_by(|a, b| b - a <= MERGE_GAP) {
                send(run[0] as usize, run[run.len() - 1] as usize);
            }
        }
        self.dirty.clear();
    }
}

fn storage_buffer(device: &wgpu::Device, label: &str, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Every drawn entity's instance data, a slot each, kept on the CPU (the instance buffers that
/// draws read are filled from it, see `instances`), and the materials they use, each once, in a
/// storage buffer with a CPU copy, so what a frame changes goes up in a few writes.
pub(super) struct ObjectSlots {
    /// By slot.
    records: Vec<InstanceRaw>,
    /// Slots written since the instance buffers last took them.
    pub changed: Vec<u32>,
    /// The bounding spheres of what those slots held before and after (before only where it
    /// differs): where shadows may have changed. Kept only while `tracks_moves`: while some
    /// light casts shadows.
    pub moved: Vec<(DVec3, f32)>,
    pub tracks_moves: bool,
    materials: Mirrored<MaterialRaw>,
    material_index: HashMap<[u32; 16], u32>,
    pub bind_group: wgpu::BindGroup,
    pub slot_of: SlotTable,
    /// Each slot's bounding sphere in the world (centre in f64), made when the slot is written:
    /// what culling tests.
    spheres: Vec<(DVec3, f32)>,
    /// Whether each slot's matrix mirrors: beside the spheres, so culling reads neither the
    /// records nor another cache line for it.
    mirrors: Vec<bool>,
    free: Vec<u32>,
    /// A slot was given out or taken back since the draw list was built.
    pub membership_changed: bool,
    /// More entities than one instance buffer holds were reported: said once, not every frame.
    overflow_reported: bool,
}

impl ObjectSlots {
    pub fn new(device: &wgpu::Device, layout: &wgpu::BindGroupLayout) -> Self {
        let materials = Mirrored::new(device, "materials", INITIAL_MATERIAL_SLOTS);
        Self {
            bind_group: bind_group(device, layout, &materials.buffer),
            records: Vec::new(),
            changed: Vec::new(),
            moved: Vec::new(),
            tracks_moves: false,
            materials,
            material_index: HashMap::new(),
            slot_of: SlotTable::default(),
            spheres: Vec::new(),
            mirrors: Vec::new(),
            free: Vec::new(),
            membership_changed: false,
            overflow_reported: false,
        }
    }

    /// Every slot's record, by slot.
    pub fn records(&self) -> &[InstanceRaw] {
        &self.records
    }

    /// Sets `entity`'s slot (a freed one first, if it has none) and its bounding sphere, from
    /// `mesh_sphere`, its mesh's (`None` for a mesh with no bounds: never culled). Its material
    /// is looked up only for a new slot or a changed surface: a moving entity keeps the index
    /// it has.
    pub fn write(
        &mut self,
        entity: Entity,
        matrices: &DrawMatrices,
        surface: &Ref<Surface>,
        mesh_sphere: Option<(Vec3, f32)>,
    ) {
        let (slot, known) = match self.slot_of.get(entity) {
            Some(slot) => (slot, true),
            None => {
                let slot = self.free.pop().unwrap_or(self.slot_of.len() as u32);
                self.slot_of.insert(entity, slot);
                self.membership_changed = true;
                (slot, false)
            }
        };
        let material = match self.records.get(slot as usize) {
            Some(record) if known && !surface.is_changed() => record.material(),
            _ => self.material(MaterialRaw::new(surface)),
        };
        let at = slot as usize;
        if self.records.len() <= at {
            self.records.resize(at + 1, bytemuck::Zeroable::zeroed());
        }
        self.records[at] = InstanceRaw::new(matrices, material);
        self.changed.push(slot);
        let sphere = mesh_sphere.map_or((DVec3::ZERO, f32::INFINITY), |local| {
            super::culling::world_sphere(matrices, local)
        });
        if self.spheres.len() <= at {
            self.spheres.resize(at + 1, (DVec3::ZERO, f32::INFINITY));
            self.mirrors.resize(at + 1, false);
        }
        self.mirrors[at] = matrices.mirrored;
        let before = std::mem::replace(&mut self.spheres[at], sphere);
        if self.tracks_moves {
            if known && before != sphere {
                self.moved.push(before);
            }
            self.moved.push(sphere);
        }
    }

    /// The world bounding sphere of what `slot` holds, as last written.
    pub fn sphere(&self, slot: u32) -> Option<(DVec3, f32)> {
        self.spheres.get(slot as usize).copied()
    }

    /// Whether the matrix of what `slot` holds mirrors, as last written.
    pub fn mirrors(&self, slot: u32) -> bool {
        self.mirrors.get(slot as usize).copied().unwrap_or(false)
    }

    /// The index of `material` in the material buffer, added if it is new. Materials are kept
    /// for the renderer's life: a scene has few, and an edit adds one.
    fn material(&mut self, material: MaterialRaw) -> u32 {
        let next = self.material_index.len() as u32;
        let index = *self.material_index.entry(material.bits()).or_insert(next);
        if index == next {
            self.materials.set(index, material);
        }
        index
    }

    pub fn material_count(&self) -> usize {
        self.material_index.len()
    }

    pub fn release(&mut self, entity: Entity) {
        if let Some(slot) = self.slot_of.remove(entity) {
            self.free.push(slot);
            self.membership_changed = true;
        }
    }

    /// Takes back every slot from `first` on: what an instance buffer that cannot hold them
    /// leaves undrawn.
    fn take_back_from(&mut self, first: usize) {
        self.slot_of.retain(|slot| (slot as usize) < first);
        self.free.retain(|&slot| (slot as usize) < first);
        self.changed.retain(|&slot| (slot as usize) < first);
        self.records.truncate(first);
        self.spheres.truncate(first);
        self.mirrors.truncate(first);
        self.membership_changed = true;
    }

    /// Sends the materials written since the last flush, growing their buffer first where
    /// needed; entities past what one instance buffer holds are taken back, and reported once.
    /// Returns the buffers made.
    pub fn flush(
        &mut self,
        gpu: &Gpu,
        layout: &wgpu::BindGroupLayout,
        problems: &mut Vec<String>,
    ) -> u64 {
        let limits = gpu.device.limits();
        let most_entities = (limits.max_buffer_size / std::mem::size_of::<InstanceRaw>() as u64)
            .min(u64::from(u32::MAX)) as usize;
        if self.records.len() > most_entities {
            if !self.overflow_reported {
                problems.push(format!(
                    "{} entities are more than the {most_entities} one buffer of this device holds; those past them are not drawn",
                    self.records.len()
                ));
                self.overflow_reported = true;
            }
            self.take_back_from(most_entities);
        }
        let most_materials = (limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            / std::mem::size_of::<MaterialRaw>() as u64) as usize;
        let grown = self
            .materials
            .grow(gpu, most_materials)
            .unwrap_or_else(|e| {
                problems.push(e);
                false
            });
        if grown {
            self.bind_group = bind_group(&gpu.device, layout, &self.materials.buffer);
        }
        self.materials.send(&gpu.queue);
        u64::from(grown)
    }
}

/// Each entity's slot, found by the entity's index in the World, so the per-entity path of a
/// frame hashes and probes nothing: a vector by entity index, as long as the largest index
/// that has a slot.
#[derive(Default)]
pub(super) struct SlotTable {
    /// By entity index: the entity (its generation tells a reused index apart) and its slot.
    by_index: Vec<Option<(Entity, u32)>>,
    len: usize,
}

impl SlotTable {
    pub fn get(&self, entity: Entity) -> Option<u32> {
        match self.by_index.get(entity.index_u32() as usize) {
            Some(&Some((held, slot))) if held == entity => Some(slot),
            _ => None,
        }
    }

    pub fn contains(&self, entity: Entity) -> bool {
        self.get(entity).is_some()
    }

    pub fn len(&self) -> usize {
        self.len
    }

    fn insert(&mut self, entity: Entity, slot: u32) {
        let at = entity.index_u32() as usize;
        if self.by_index.len() <= at {
            self.by_index.resize(at + 1, None);
        }
        if self.by_index[at].replace((entity, slot)).is_none() {
            self.len += 1;
        }
    }

    fn remove(&mut self, entity: Entity) -> Option<u32> {
        let slot = self.get(entity)?;
        self.by_index[entity.index_u32() as usize] = None;
        self.len -= 1;
        Some(slot)
    }

    /// Keeps the entities whose slot `keep` says so.
    fn retain(&mut self, mut keep: impl FnMut(u32) -> bool) {
        for held in &mut self.by_index {
            if held.is_some_and(|(_, slot)| !keep(slot)) {
                *held = None;
                self.len -= 1;
            }
        }
    }
}

fn bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    materials: &wgpu::Buffer,
) -> wgpu::BindGroup {
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("materials"),
        layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: materials.as_entire_binding(),
        }],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_slot_belongs_to_its_entity_not_to_a_later_one_at_the_same_index() {
        let entity = |index: u32, generation: u32| {
            Entity::from_index_and_generation(
                Entity::from_raw_u32(index).unwrap().index(),
                bevy_ecs::entity::EntityGeneration::FIRST.after_versions(generation),
            )
        };
        let (first, second) = (entity(1, 0), entity(5, 0));
        let reused = entity(1, 1);
        let mut slots = SlotTable::default();
        slots.insert(first, 7);
        slots.insert(second, 3);
        assert_eq!(
            (slots.get(first), slots.get(second), slots.len()),
            (Some(7), Some(3), 2)
        );
        assert_eq!(
            slots.get(reused),
            None,
            "a later entity at index 1 has no slot"
        );
        assert_eq!(slots.remove(reused), None);
        assert_eq!(slots.remove(first), Some(7));
        assert_eq!((slots.get(first), slots.len()), (None, 1));
        slots.insert(reused, 9);
        slots.retain(|slot| slot > 5);
        assert_eq!(
            (slots.get(second), slots.get(reused), slots.len()),
            (None, Some(9), 1)
        );
    }
}
