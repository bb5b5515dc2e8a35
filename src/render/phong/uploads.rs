//! Keeping the GPU copies current: the systems that upload meshes, textures and per-entity
//! slots, each only for what changed (or everything, for a renderer just made).

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};
use wgpu::util::DeviceExt;

use super::PhongRenderer;
use super::instances::MERGE_GAP;
use crate::core::color::ColorMode;
use crate::core::material::{MapRole, Maps};
use crate::core::texture::TextureImage;
use crate::core::transform::DrawMatrices;
use crate::ecs::components::{MeshId, Meshes, Surface, Textures, WorldMatrices};
use crate::render::Gpu;
use crate::render::gpu_types::{InstanceRaw, MaterialRaw};
use crate::render::target::eight_bit_format;

/// How many materials the material buffer starts with; it doubles as needed.
const INITIAL_MATERIAL_SLOTS: u64 = 16;

/// How much the renderer has copied to the GPU and made there since it was made: what tests and
/// benchmarks read to tell that unchanged data is not uploaded again and that a frame makes no
/// buffers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UploadStats {
    pub meshes: u64,
    pub textures: u64,
    /// Entity slots written on the CPU side.
    pub object_slots: u64,
    /// Writes of entity records to the instance buffers: the changed ones in contiguous runs,
    /// or a buffer whole where what it holds changed.
    pub object_writes: u64,
    /// Buffers made for materials, instance lists and draw arguments (meshes aside).
    pub buffers: u64,
    /// Times the draw list was built: once, then whenever entities join, leave or change mesh
    /// or maps.
    pub draw_lists: u64,
}

/// An image's GPU copies, as colour and as data, each made the first time a map needs it
/// (`Some(None)`: the device could not take it).
#[derive(Default)]
pub(super) struct GpuImage {
    pub copies: [Option<Option<wgpu::TextureView>>; 2],
}

impl GpuImage {
    /// Where in `copies` the image read as colour (or as data) goes.
    fn copy_index(colour: bool) -> usize {
        usize::from(!colour)
    }

    /// Drops the colour copy, which the colour mode decides; the data copy does not depend on
    /// it.
    pub fn forget_colour_copy(&mut self) {
        self.copies[Self::copy_index(true)] = None;
    }
}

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
    materials: Mirrored<MaterialRaw>,
    material_index: HashMap<[u32; 16], u32>,
    pub bind_group: wgpu::BindGroup,
    pub slot_of: SlotTable,
    /// Each slot's bounding sphere in the world (centre in f64), made when the slot is written:
    /// what culling tests.
    spheres: Vec<(DVec3, f32)>,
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
            materials,
            material_index: HashMap::new(),
            slot_of: SlotTable::default(),
            spheres: Vec::new(),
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
    fn write(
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
        }
        self.spheres[at] = sphere;
    }

    /// The world bounding sphere of what `slot` holds, as last written.
    pub fn sphere(&self, slot: u32) -> Option<(DVec3, f32)> {
        self.spheres.get(slot as usize).copied()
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

    fn release(&mut self, entity: Entity) {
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
        self.membership_changed = true;
    }

    /// Sends the materials written since the last flush, growing their buffer first where
    /// needed; entities past what one instance buffer holds are taken back, and reported once.
    /// Returns the buffers made.
    fn flush(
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

/// Brings `uploaded` in step with `wanted`, by position: an entry whose `Arc` is already there
/// is kept, any other is made by `upload`. Returns how many were uploaded.
fn sync_by_identity<T, G>(
    uploaded: &mut Vec<(Arc<T>, G)>,
    wanted: &[Arc<T>],
    mut upload: impl FnMut(&T) -> G,
) -> u64 {
    uploaded.truncate(wanted.len());
    let mut count = 0;
    for (i, item) in wanted.iter().enumerate() {
        if uploaded
            .get(i)
            .is_some_and(|(known, _)| Arc::ptr_eq(known, item))
        {
            continue;
        }
        let entry = (item.clone(), upload(item));
        count += 1;
        if i < uploaded.len() {
            uploaded[i] = entry;
        } else {
            uploaded.push(entry);
        }
    }
    count
}

impl PhongRenderer {
    fn sync_meshes(&mut self, meshes: &Meshes) {
        self.stats.meshes +=
            self.meshes
                .sync(&self.gpu, &meshes.0, self.color_mode, &mut self.problems);
    }

    /// Keeps each image's GPU copies while the image stays; a new or changed image gets an
    /// empty entry, which the maps that use it fill.
    fn sync_textures(&mut self, textures: &Textures) {
        let mut kept = std::mem::take(&mut self.textures);
        sync_by_identity(&mut kept, &textures.0, |_| GpuImage::default());
        self.textures = kept;
        // Groups name images by index, and the indices may now be other images.
        self.map_groups.clear();
    }

    /// Makes the bind group of one set of maps, uploading the images it needs.
    pub(super) fn prepare_maps(&mut self, maps: Maps<u32>) {
        if self.map_groups.contains_key(&maps) {
            return;
        }
        let mut views = Vec::new();
        for role in MapRole::ALL {
            let view = match maps.get(role) {
                Some(&index) => self.image_view(index, role.is_colour()),
                None => Some(self.blank()),
            };
            views.push(view);
        }
        let group = match views.as_slice() {
            [Some(diffuse), Some(specular), Some(emission)] => {
                let sampler = self.sampler();
                let (diffuse, specular, emission) =
                    (diffuse.clone(), specular.clone(), emission.clone());
                Some(
                    self.gpu
                        .device
                        .create_bind_group(&wgpu::BindGroupDescriptor {
                            label: Some("maps"),
                            layout: self.pipelines.texture_layout(&self.gpu.device),
                            entries: &[
                                wgpu::BindGroupEntry {
                                    binding: 0,
                                    resource: wgpu::BindingResource::TextureView(&diffuse),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 1,
                                    resource: wgpu::BindingResource::Sampler(&sampler),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 2,
                                    resource: wgpu::BindingResource::TextureView(&specular),
                                },
                                wgpu::BindGroupEntry {
                                    binding: 3,
                                    resource: wgpu::BindingResource::TextureView(&emission),
                                },
                            ],
                        }),
                )
            }
            // An image the device refused was reported: the parts using it are not drawn.
            _ => None,
        };
        self.map_groups.insert(maps, group);
    }

    /// The image at `index` on the GPU, as colour or as data, uploaded the first time; `None`
    /// (reported) where the device cannot hold it.
    fn image_view(&mut self, index: u32, colour: bool) -> Option<wgpu::TextureView> {
        let (image, copies) = self.textures.get(index as usize)?;
        let copy = GpuImage::copy_index(colour);
        if let Some(made) = &copies.copies[copy] {
            return made.clone();
        }
        let image = image.clone();
        let made = self.upload_texture(&image, colour);
        self.textures[index as usize].1.copies[copy] = Some(made.clone());
        made
    }

    /// A 1x1 white image, for the maps a textured part does not have: it multiplies by one.
    fn blank(&mut self) -> wgpu::TextureView {
        if let Some(blank) = &self.blank {
            return blank.clone();
        }
        let white = TextureImage {
            width: 1,
            height: 1,
            rgba: vec![255; 4],
        };
        let view = self.create_texture(&white, true);
        self.blank = Some(view.clone());
        view
    }

    fn sampler(&mut self) -> wgpu::Sampler {
        let device = &self.gpu.device;
        // wgpu takes a clamp of 1 as off; an adapter without anisotropy ignores the rest.
        let anisotropy_clamp = if self.anisotropic { 16 } else { 1 };
        self.sampler
            .get_or_insert_with(|| {
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("maps"),
                    address_mode_u: wgpu::AddressMode::Repeat,
                    address_mode_v: wgpu::AddressMode::Repeat,
                    mag_filter: wgpu::FilterMode::Linear,
                    min_filter: wgpu::FilterMode::Linear,
                    // Trilinear: a minified texture is the mean of what a pixel covers, not the
                    // texel its centre happens to land on; anisotropy follows a footprint that a
                    // grazing angle stretches.
                    mipmap_filter: wgpu::MipmapFilterMode::Linear,
                    anisotropy_clamp,
                    ..Default::default()
                })
            })
            .clone()
    }

    /// The image on the GPU, or `None` (reported) where the device cannot hold it.
    fn upload_texture(&mut self, image: &TextureImage, colour: bool) -> Option<wgpu::TextureView> {
        let largest = self.gpu.device.limits().max_texture_dimension_2d;
        if image.width > largest || image.height > largest {
            self.problems.push(format!(
                "a {}x{} texture is larger than the {largest} pixels a side the device takes; the parts using it are not drawn",
                image.width, image.height
            ));
            return None;
        }
        let gpu = self.gpu.clone();
        self.stats.textures += 1;
        gpu.scoped(|| self.create_texture(image, colour))
            .map_err(|e| {
                self.problems
                    .push(format!("a texture could not be uploaded: {e}"))
            })
            .ok()
    }

    /// A colour image is stored as the scene's colour pipeline reads colour (sRGB-decoded in
    /// Srgb mode); a data image (a specular map's strengths) as it is.
    fn create_texture(&mut self, image: &TextureImage, colour: bool) -> wgpu::TextureView {
        let mode = if colour {
            self.color_mode
        } else {
            ColorMode::Direct
        };
        let mut levels = image.rgba.clone();
        for level in super::mipmaps::smaller_levels(image, mode) {
            levels.extend(level);
        }
        let texture = self.gpu.device.create_texture_with_data(
            &self.gpu.queue,
            &wgpu::TextureDescriptor {
                label: Some("map"),
                size: wgpu::Extent3d {
                    width: image.width,
                    height: image.height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: super::mipmaps::level_count(image.width, image.height),
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: eight_bit_format(mode),
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &levels,
        );
        texture.create_view(&wgpu::TextureViewDescriptor::default())
    }
}

/// Entities whose slot, or place in the draw list, is out of date.
type ObjectChanged = Or<(Changed<WorldMatrices>, Changed<Surface>, Changed<MeshId>)>;

/// What an entity's slot and place in the draw list are made from.
type ObjectData = (
    Entity,
    &'static WorldMatrices,
    Ref<'static, Surface>,
    Ref<'static, MeshId>,
);

/// Uploads meshes the renderer has not seen (all of them after a reload replaces the list), and
/// vertex colours again after a change of colour mode. A renderer inserted after the scene (a new
/// one for a new colour mode) starts empty and takes everything.
pub fn upload_meshes(mut renderer: ResMut<PhongRenderer>, meshes: Res<Meshes>) {
    let recolor = renderer.meshes.colors_not_in(renderer.color_mode);
    if meshes.is_changed() || renderer.fresh || recolor {
        renderer.sync_meshes(&meshes);
    }
}

/// Uploads the images and bind groups the parts' maps need that the renderer has not made;
/// an untextured scene has none and builds nothing.
pub fn upload_textures(
    mut renderer: ResMut<PhongRenderer>,
    textures: Res<Textures>,
    all: Query<&Surface>,
    changed: Query<&Surface, Changed<Surface>>,
) {
    if textures.0.is_empty() {
        return;
    }
    let everything =
        textures.is_changed() || renderer.fresh || std::mem::take(&mut renderer.maps_outdated);
    if everything {
        renderer.sync_textures(&textures);
    }
    // Every surface after new images, else only those that changed: a still frame looks at
    // none.
    let surfaces: Vec<&Surface> = if everything {
        all.iter().collect()
    } else {
        changed.iter().collect()
    };
    for surface in surfaces.into_iter().filter(|s| !s.maps.is_empty()) {
        renderer.prepare_maps(surface.maps.map(|_, t| Some(t.0)));
    }
}

/// Writes the slot of every entity whose matrices, material or mesh changed (of every entity,
/// after the mesh list changed), frees the slots of entities that went away or can no longer be
/// drawn (a singular transform), and sends the new materials; the records reach the instance
/// buffers in `cull` and `draw_shadows`. Runs
/// after the mesh and texture uploads, which read `fresh` before this clears it.
pub fn upload_objects(
    mut renderer: ResMut<PhongRenderer>,
    changed: Query<ObjectData, ObjectChanged>,
    all: Query<ObjectData>,
    mut removed: RemovedComponents<MeshId>,
) {
    let renderer = &mut *renderer;
    // A changed mesh list may have moved any entity's mesh: every slot is written again.
    let meshes_moved = renderer.meshes.generation != renderer.spheres_generation;
    renderer.spheres_generation = renderer.meshes.generation;
    let everything = std::mem::take(&mut renderer.fresh) || meshes_moved;
    let objects = &mut renderer.objects;
    for entity in removed.read() {
        objects.release(entity);
    }
    // One of the two, chosen without a boxed iterator: `take(0)` stops before the first item.
    let limit = |on: bool| if on { usize::MAX } else { 0 };
    let to_write = all
        .iter()
        .take(limit(everything))
        .chain(changed.iter().take(limit(!everything)));
    let mut draws_changed = everything;
    for (entity, matrices, surface, mesh) in to_write {
        draws_changed |= surface.is_changed() || mesh.is_changed();
        match &matrices.0 {
            Ok(matrices) => {
                let mesh_sphere = renderer
                    .meshes
                    .get(mesh.0)
                    .and_then(|uploaded| uploaded.bounds)
                    .map(super::culling::sphere_of);
                objects.write(entity, matrices, &surface, mesh_sphere);
                renderer.stats.object_slots += 1;
            }
            Err(_) => objects.release(entity),
        }
    }
    renderer.draw_list.stale |= draws_changed;
    let made = objects.flush(
        &renderer.gpu,
        renderer.pipelines.material_layout(),
        &mut renderer.problems,
    );
    renderer.stats.buffers += made;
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
