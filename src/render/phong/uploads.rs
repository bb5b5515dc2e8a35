//! Keeping the GPU copies current: the systems that upload meshes, textures and per-entity
//! slots (`slots`), each only for what changed (or everything, for a renderer just made).

use std::sync::Arc;

use bevy_ecs::prelude::*;

use super::bindings::{MAP_SAMPLER_BINDING, map_binding};
use super::{PhongRenderer, streams};
use crate::core::color::ColorMode;
use crate::core::material::{MapRole, Maps};
use crate::core::texture::TextureImage;
use crate::ecs::components::{MeshId, Meshes, Surface, Textures, WorldMatrices};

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
    /// The copies of the image this one replaced in a reload, where it had them and was the
    /// same size: drawn in their place while they are streamed (see `streams`).
    stand_ins: [Option<wgpu::TextureView>; 2],
}

impl GpuImage {
    /// Where in `copies` the image read as colour (or as data) goes.
    pub fn copy_index(colour: bool) -> usize {
        usize::from(!colour)
    }

    /// Drops the colour copy, which the colour mode decides; the data copy does not depend on
    /// it.
    pub fn forget_colour_copy(&mut self) {
        self.copies[Self::copy_index(true)] = None;
        self.stand_ins[Self::copy_index(true)] = None;
    }

    /// The entry of `image`, which replaces `replaced` (of `replaced_image`) at its place: its
    /// copies stand in where the two are the same size, as an edited texture is. An image of
    /// another size is another texture: drawing it meanwhile would show the wrong one.
    fn replacing(image: &TextureImage, replaced_image: &TextureImage, replaced: GpuImage) -> Self {
        let same_size =
            (image.width, image.height) == (replaced_image.width, replaced_image.height);
        let [colour, data] = [0, 1].map(|copy| {
            let whole = replaced.copies[copy].clone().flatten();
            whole
                .or(replaced.stand_ins[copy].clone())
                .filter(|_| same_size)
        });
        Self {
            copies: [None, None],
            stand_ins: [colour, data],
        }
    }
}

impl PhongRenderer {
    fn sync_meshes(&mut self, meshes: &Meshes) {
        self.stats.meshes +=
            self.meshes
                .sync(&self.gpu, &meshes.0, self.color_mode, &mut self.problems);
    }

    /// Keeps each image's GPU copies while the image stays; a new or changed image gets an
    /// empty entry, which the maps that use it fill, with the copies of the one it replaced
    /// standing in (see [`GpuImage::replacing`]).
    fn sync_textures(&mut self, textures: &Textures) {
        let mut kept = std::mem::take(&mut self.textures);
        kept.truncate(textures.0.len());
        for (i, image) in textures.0.iter().enumerate() {
            match kept.get_mut(i) {
                Some((known, _)) if Arc::ptr_eq(known, image) => {}
                Some(entry) => {
                    let replaced = std::mem::take(&mut entry.1);
                    *entry = (
                        image.clone(),
                        GpuImage::replacing(image, &entry.0, replaced),
                    );
                    // A stream into the place is of an image no longer there.
                    self.streams.retain(|stream| stream.image != i);
                }
                None => kept.push((image.clone(), GpuImage::default())),
            }
        }
        self.streams.retain(|stream| stream.image < kept.len());
        self.textures = kept;
        // Groups name images by index, and the indices may now be other images.
        self.map_groups.clear();
    }

    /// Whether an image is still being written over frames: the frames after it must come,
    /// still or not, until it is whole and drawn.
    pub fn uploads_pending(&self) -> bool {
        !self.streams.is_empty()
    }

    /// Writes this frame's share of the streamed images; an image now whole takes its
    /// stand-in's place, and every set of maps is made again.
    fn advance_streams(&mut self) {
        let mut budget = self.stream_share;
        let mut whole = Vec::new();
        for (k, stream) in self.streams.iter_mut().enumerate() {
            if budget == 0 {
                break;
            }
            budget -= stream.advance(&self.gpu, budget).min(budget);
            if stream.is_whole() {
                whole.push(k);
            }
        }
        for k in whole.into_iter().rev() {
            let stream = self.streams.swap_remove(k);
            let view = stream
                .texture
                .create_view(&wgpu::TextureViewDescriptor::default());
            let entry = &mut self.textures[stream.image].1;
            entry.copies[stream.copy] = Some(Some(view));
            entry.stand_ins[stream.copy] = None;
            self.map_groups.clear();
            self.maps_outdated = true;
        }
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
        // An image the device refused was reported: the parts using it are not drawn.
        let group = views.into_iter().collect::<Option<Vec<_>>>().map(|views| {
            let sampler = self.sampler();
            let mut entries: Vec<wgpu::BindGroupEntry> = (MapRole::ALL.iter().zip(&views))
                .map(|(&role, view)| wgpu::BindGroupEntry {
                    binding: map_binding(role),
                    resource: wgpu::BindingResource::TextureView(view),
                })
                .collect();
            entries.push(wgpu::BindGroupEntry {
                binding: MAP_SAMPLER_BINDING,
                resource: wgpu::BindingResource::Sampler(&sampler),
            });
            self.gpu
                .device
                .create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("maps"),
                    layout: self.pipelines.texture_layout(&self.gpu.device),
                    entries: &entries,
                })
        });
        self.map_groups.insert(maps, group);
    }

    /// The image at `index` on the GPU, as colour or as data, uploaded the first time; `None`
    /// (reported) where the device cannot hold it. Where a copy stands in for it, that is
    /// drawn while the image is streamed.
    fn image_view(&mut self, index: u32, colour: bool) -> Option<wgpu::TextureView> {
        let (image, copies) = self.textures.get(index as usize)?;
        let copy = GpuImage::copy_index(colour);
        if let Some(made) = &copies.copies[copy] {
            return made.clone();
        }
        if let Some(stand_in) = copies.stand_ins[copy].clone() {
            let place = (index as usize, copy);
            if !self.streams.iter().any(|s| (s.image, s.copy) == place) {
                let mode = self.mode(colour);
                let stream = streams::Stream::new(&self.gpu, place, image.clone(), mode);
                self.streams.push(stream);
                self.stats.textures += 1;
            }
            return Some(stand_in);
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
        let white = TextureImage::new(1, 1, vec![255; 4]);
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

    /// How an image is stored: as colour, the way the scene's colour pipeline reads colour
    /// (sRGB-decoded in Srgb mode); as data (a specular map's strengths), as it is.
    fn mode(&self, colour: bool) -> ColorMode {
        if colour {
            self.color_mode
        } else {
            ColorMode::Direct
        }
    }

    /// The image on the GPU, all its levels written now.
    fn create_texture(&mut self, image: &TextureImage, colour: bool) -> wgpu::TextureView {
        let mode = self.mode(colour);
        let texture = streams::map_texture(&self.gpu, image, mode);
        streams::write_whole(&self.gpu, &texture, image, mode);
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
    renderer.advance_streams();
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
