//! The Phong render pass: GPU copies of meshes, textures and per-entity uniforms, kept current by
//! systems that upload only what changed (`uploads`), the pipelines (`pipelines`), and the
//! draw that reads them.
//!
//! Per-entity data lives in one uniform buffer, one slot per entity (its size rounded up to the
//! adapter's uniform offset alignment), bound at a dynamic offset: a frame allocates no buffer
//! and no bind group.

mod mipmaps;
mod pipelines;
mod shadows;
mod uploads;

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DVec3, Mat4};

use super::gpu_types::{GlobalsRaw, ObjectRaw};
use super::target::{FrameViews, TargetFormat};
use super::{Gpu, RenderError};
use crate::core::color::ColorMode;
use crate::core::material::Maps;
use crate::core::mesh::{MeshData, box_under};
use crate::core::texture::TextureImage;
use crate::core::transform::Transform;
use crate::ecs::components::{
    Camera, Light, LightMarker, MeshId, SceneLook, Surface, WorldMatrices,
};
pub use pipelines::Lighting;
use pipelines::{Pipelines, Variant};
#[cfg(test)]
pub(crate) use pipelines::{shader_source, shadowed_shader_source};
pub use shadows::ShadowSlot;
use uploads::{GpuImage, GpuMesh, INITIAL_OBJECT_SLOTS, ObjectSlots};
pub use uploads::{UploadStats, upload_meshes, upload_objects, upload_textures};

/// One part to draw, in the order draws are sorted: by pipeline, then maps, so binds change
/// least.
#[derive(PartialEq, Eq, PartialOrd, Ord)]
struct Draw {
    variant: Variant,
    maps: Option<Maps<u32>>,
    mesh: u32,
    slot: u32,
    /// A light's marker casts no shadow: it would hide its own light.
    casts_shadows: bool,
}

/// Everything the pass keeps on the GPU. A resource of the World, so the upload systems can see
/// change flags.
#[derive(Resource)]
pub struct PhongRenderer {
    gpu: Gpu,
    color_mode: ColorMode,
    pipelines: Pipelines,
    globals_buffer: wgpu::Buffer,
    globals_bind_group: wgpu::BindGroup,
    objects: ObjectSlots,
    sampler: Option<wgpu::Sampler>,
    /// Each image of the scene, with the copies of it its maps need.
    textures: Vec<(Arc<TextureImage>, GpuImage)>,
    /// One bind group per set of maps the parts use, by image index; `None` where the device
    /// refused an image of it: parts using it are not drawn.
    map_groups: HashMap<Maps<u32>, Option<wgpu::BindGroup>>,
    /// White, for the maps a textured part does not have.
    blank: Option<wgpu::TextureView>,
    /// Only while some light casts shadows.
    shadow_maps: Option<shadows::ShadowMaps>,
    /// The device refused shadows once: they are not tried again.
    shadows_refused: bool,
    anisotropic: bool,
    /// `None` where the device could not take the mesh.
    meshes: Vec<(Arc<MeshData>, Option<GpuMesh>)>,
    stats: UploadStats,
    /// What the device refused since the last [`Self::take_problems`].
    problems: Vec<String>,
    /// Made since the last upload: the next one takes everything in the World, not just what
    /// changed (a resource's own added flag does not survive `World::resource_scope`).
    fresh: bool,
}

impl PhongRenderer {
    /// The pass for `target`, or the device's reason it cannot be made (uniform buffers
    /// smaller than the shader's, say).
    pub fn new(
        gpu: &Gpu,
        target: TargetFormat,
        color_mode: ColorMode,
    ) -> Result<Self, RenderError> {
        let device = &gpu.device;
        let made = gpu.scoped(|| {
            let pipelines = Pipelines::new(device, target);
            let globals_buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("globals"),
                size: std::mem::size_of::<GlobalsRaw>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("globals"),
                layout: &pipelines.globals_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: globals_buffer.as_entire_binding(),
                }],
            });
            let stride = (std::mem::size_of::<ObjectRaw>() as u32)
                .next_multiple_of(device.limits().min_uniform_buffer_offset_alignment);
            let objects = ObjectSlots::new(
                device,
                &pipelines.object_layout,
                stride,
                INITIAL_OBJECT_SLOTS,
            );
            (pipelines, globals_buffer, globals_bind_group, objects)
        });
        let (pipelines, globals_buffer, globals_bind_group, objects) =
            made.map_err(|e| RenderError::Gpu(format!("the Phong pass cannot be set up: {e}")))?;
        Ok(Self {
            gpu: gpu.clone(),
            color_mode,
            pipelines,
            globals_buffer,
            globals_bind_group,
            objects,
            sampler: None,
            textures: Vec::new(),
            map_groups: HashMap::new(),
            blank: None,
            shadow_maps: None,
            shadows_refused: false,
            anisotropic: true,
            meshes: Vec::new(),
            stats: UploadStats::default(),
            problems: Vec::new(),
            fresh: true,
        })
    }

    /// What the device refused since the last call (meshes or images too large for it,
    /// pipelines it would not build: each is left out of the frames that follow), then what it
    /// reported on its own.
    pub fn take_problems(&mut self) -> Vec<String> {
        let mut problems = std::mem::take(&mut self.problems);
        problems.extend(self.gpu.take_errors());
        problems
    }

    /// Chooses where lighting is evaluated; before the first draw, as pipelines are built then.
    pub fn with_lighting(mut self, lighting: Lighting) -> Self {
        self.pipelines.set_lighting(lighting);
        self
    }

    /// Chooses whether textures are filtered anisotropically (the default); before the first
    /// textured upload, as the sampler is made then.
    pub fn with_anisotropy(mut self, anisotropic: bool) -> Self {
        self.anisotropic = anisotropic;
        self
    }

    /// How many pipelines exist: one per variant the scene has drawn.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.count()
    }

    /// Whether `entity` has a uniform slot: every drawn part has one, a part that cannot be
    /// drawn (a singular transform) never gets one.
    pub fn has_slot(&self, entity: Entity) -> bool {
        self.objects.slot_of.contains_key(&entity)
    }

    pub fn upload_stats(&self) -> UploadStats {
        self.stats
    }

    /// Whether any texture has been uploaded or its bind group layout built.
    pub fn has_texture_resources(&self) -> bool {
        self.pipelines.has_texture_layout() || !self.map_groups.is_empty()
    }

    /// Records the pass into `encoder`; `frame` must match the target the renderer was made for.
    pub fn draw(
        &mut self,
        world: &mut World,
        encoder: &mut wgpu::CommandEncoder,
        frame: FrameViews<'_>,
    ) {
        let size = frame.size;
        let aspect = size.0 as f32 / size.1.max(1) as f32;
        // Without a camera (no scene has loaded yet) the frame is the background alone.
        let camera = world.query::<&Camera>().iter(world).next().copied();
        let lights: Vec<(Light, DVec3)> = world
            .query::<(&Light, &Transform)>()
            .iter(world)
            .map(|(light, transform)| (*light, transform.translation))
            .collect();
        let (shadow_layers, layer_count) = shadows::assign_layers(lights.iter().map(|(l, _)| l));
        self.prepare_shadows(layer_count);
        if let Some(camera) = &camera {
            let shading = world
                .get_resource::<SceneLook>()
                .map_or_else(Default::default, |look| look.shading);
            let globals = GlobalsRaw::new(
                camera,
                aspect,
                shading,
                lights
                    .iter()
                    .zip(&shadow_layers)
                    .map(|((light, at), layer)| (light, *at, *layer)),
            );
            self.gpu
                .queue
                .write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));
        }

        let mut draws: Vec<Draw> = world
            .query::<(Entity, &MeshId, &WorldMatrices, &Surface, Has<LightMarker>)>()
            .iter(world)
            .filter(|(_, _, matrices, _, _)| camera.is_some() && matrices.0.is_ok())
            .filter_map(|(entity, mesh, _, surface, marker)| {
                let slot = *self.objects.slot_of.get(&entity)?;
                let maps = (!surface.maps.is_empty()).then(|| surface.maps.map(|_, t| Some(t.0)));
                let variant = if maps.is_some() {
                    Variant::Textured
                } else {
                    Variant::Untextured
                };
                Some(Draw {
                    variant,
                    maps,
                    mesh: mesh.0,
                    slot,
                    casts_shadows: !marker,
                })
            })
            .collect();
        draws.sort_unstable();
        for variant in [Variant::Untextured, Variant::Textured] {
            if draws.iter().any(|d| d.variant == variant) {
                self.problems
                    .extend(self.pipelines.prepare(&self.gpu, variant));
            }
        }
        if let Some(camera) = &camera {
            let casters: Vec<(u32, u32)> = draws
                .iter()
                .filter(|d| d.casts_shadows)
                .map(|d| (d.mesh, d.slot))
                .collect();
            self.draw_shadows(world, encoder, camera, &lights, &shadow_layers, &casters);
        }

        let background = world
            .get_resource::<SceneLook>()
            .copied()
            .unwrap_or_default()
            .background;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("phong"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: frame.color,
                depth_slice: None,
                resolve_target: frame.resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: background.x.into(),
                        g: background.y.into(),
                        b: background.z.into(),
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: frame.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: frame
                .timestamps
                .map(|query_set| wgpu::RenderPassTimestampWrites {
                    query_set,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        if let Some(maps) = &self.shadow_maps {
            pass.set_bind_group(3, &maps.main_group, &[]);
        }
        let mut bound: Option<(Variant, Option<Maps<u32>>)> = None;
        for Draw {
            variant,
            maps,
            mesh,
            slot,
            ..
        } in draws
        {
            // What the device refused is left out (and was reported when it was refused).
            let Some(pipeline) = self.pipelines.get(variant) else {
                continue;
            };
            let image = match &maps {
                Some(maps) => match self.map_groups.get(maps).and_then(Option::as_ref) {
                    Some(bind_group) => Some(bind_group),
                    None => continue,
                },
                None => None,
            };
            let Some(mesh) = self.meshes.get(mesh as usize).and_then(|(_, m)| m.as_ref()) else {
                continue;
            };
            if bound.map(|b| b.0) != Some(variant) {
                pass.set_pipeline(pipeline);
            }
            if let Some(bind_group) = image.filter(|_| bound != Some((variant, maps))) {
                pass.set_bind_group(2, bind_group, &[]);
            }
            bound = Some((variant, maps));
            pass.set_bind_group(1, &self.objects.bind_group, &[slot * self.objects.stride]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
    }

    /// Shadow maps and pipelines exist exactly while some light casts shadows (`layers` of
    /// them in all).
    /// A device that refuses the shadow pipeline or maps leaves the scene drawn without
    /// shadows (said once), rather than dark or broken.
    fn prepare_shadows(&mut self, layers: u32) {
        let wanted = layers > 0 && !self.shadows_refused;
        if let Some(refused) = self.pipelines.set_shadowed(&self.gpu, wanted) {
            self.refuse_shadows(refused);
            return;
        }
        let fits = self
            .shadow_maps
            .as_ref()
            .is_some_and(|maps| maps.layer_count() == layers);
        if !wanted {
            self.shadow_maps = None;
        } else if !fits && let Some(pipelines) = self.pipelines.shadows() {
            let made = self.gpu.scoped(|| {
                shadows::ShadowMaps::new(
                    &self.gpu.device,
                    layers,
                    &pipelines.main_layout,
                    &pipelines.pass_layout,
                )
            });
            match made {
                Ok(maps) => self.shadow_maps = Some(maps),
                Err(e) => self.refuse_shadows(format!("the shadow maps: {e}")),
            }
        }
    }

    fn refuse_shadows(&mut self, why: String) {
        self.problems
            .push(format!("{why}; the scene is drawn without shadows"));
        self.shadows_refused = true;
        self.shadow_maps = None;
        self.pipelines.set_shadowed(&self.gpu, false);
    }

    /// Fits each shadow-casting light's views to the scene and draws the casters' depth into
    /// its layers.
    fn draw_shadows(
        &mut self,
        world: &mut World,
        encoder: &mut wgpu::CommandEncoder,
        camera: &Camera,
        lights: &[(Light, DVec3)],
        first_layers: &[Option<ShadowSlot>],
        casters: &[(u32, u32)],
    ) {
        let (Some(maps), Some(pipelines)) = (&self.shadow_maps, self.pipelines.shadows()) else {
            return;
        };
        let Ok(pipeline) = &pipelines.depth else {
            return;
        };
        // The scene's bounds, from every part the camera could see.
        let bounds = world
            .query_filtered::<(&MeshId, &WorldMatrices), Without<LightMarker>>()
            .iter(world)
            .filter_map(|(mesh, matrices)| {
                let model = matrices.0.as_ref().ok()?.model();
                let (lo, hi) = self.meshes.get(mesh.0 as usize)?.1.as_ref()?.bounds?;
                Some(box_under(lo, hi, model))
            })
            .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)));
        let Some(bounds) = bounds else {
            return;
        };
        let mut matrices = vec![Mat4::IDENTITY.to_cols_array_2d(); shadows::MAX_SHADOW_LAYERS];
        for ((light, at), slot) in lights.iter().zip(first_layers) {
            if let Some(slot) = slot {
                for (k, view) in shadows::light_views(light, *at, camera.eye, bounds)
                    .into_iter()
                    .enumerate()
                {
                    matrices[slot.first_layer as usize + k] = view.to_cols_array_2d();
                }
            }
        }
        self.gpu
            .queue
            .write_buffer(&maps.matrices, 0, bytemuck::cast_slice(&matrices));
        for (layer, view) in maps.layer_views.iter().enumerate() {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow pass"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.globals_bind_group, &[]);
            pass.set_bind_group(3, &maps.pass_group, &[]);
            for &(mesh, slot) in casters {
                let Some(mesh) = self.meshes.get(mesh as usize).and_then(|(_, m)| m.as_ref())
                else {
                    continue;
                };
                pass.set_bind_group(1, &self.objects.bind_group, &[slot * self.objects.stride]);
                pass.set_vertex_buffer(0, mesh.vertices.slice(..));
                pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
                let layer = layer as u32;
                pass.draw_indexed(0..mesh.index_count, 0, layer..layer + 1);
            }
        }
    }

    /// Whether shadow maps exist: only while some light casts shadows.
    pub fn has_shadow_resources(&self) -> bool {
        self.shadow_maps.is_some() || self.pipelines.shadows().is_some()
    }
}
