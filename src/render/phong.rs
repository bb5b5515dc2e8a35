//! The Phong render pass: GPU copies of meshes, textures and per-entity uniforms, kept current by
//! systems that upload only what changed, and the draw that reads them.
//!
//! Per-entity data lives in one uniform buffer, one 256-byte slot per entity, bound at a dynamic
//! offset: a frame allocates no buffer and no bind group. Pipelines are built on first use, so an
//! untextured scene never builds the textured one, nor a texture bind group layout.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use wgpu::util::DeviceExt;

use super::gpu_types::{GlobalsRaw, ObjectRaw};
use super::offscreen::FrameViews;
use crate::assets::mesh::{MeshData, Vertex};
use crate::assets::texture::TextureImage;
use crate::ecs::components::*;
use crate::scene::ColorMode;

const SHADER: &str = include_str!("../../shaders/phong.wgsl");
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const INITIAL_OBJECT_SLOTS: u32 = 64;

/// What the pass draws into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TargetFormat {
    pub color: wgpu::TextureFormat,
    pub sample_count: u32,
}

impl TargetFormat {
    /// The colour format for a scene's colour mode: an sRGB target encodes on write.
    pub fn for_mode(mode: ColorMode, sample_count: u32) -> Self {
        Self {
            color: eight_bit_format(mode),
            sample_count,
        }
    }
}

/// The 8-bit format of targets and textures in a colour mode: sRGB formats decode on read
/// and encode on write, plain ones pass values through.
fn eight_bit_format(mode: ColorMode) -> wgpu::TextureFormat {
    match mode {
        ColorMode::Direct => wgpu::TextureFormat::Rgba8Unorm,
        ColorMode::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
    }
}

struct GpuMesh {
    source: Arc<MeshData>,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// Draws with the textured pipeline or the plain one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Variant {
    Untextured,
    Textured,
}

/// Where the Phong terms are evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Lighting {
    /// Per fragment, as the original program's shader: the default.
    #[default]
    PerFragment,
    /// Per vertex (Gouraud), interpolated across triangles: cheaper, and blurs highlights.
    PerVertex,
}

/// How much the renderer has copied to the GPU since it was made: what tests and benchmarks
/// read to tell that unchanged data is not uploaded again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct UploadStats {
    pub meshes: u64,
    pub textures: u64,
    pub object_slots: u64,
}

/// Everything the pass keeps on the GPU. A resource of the World, so the upload systems can see
/// change flags.
#[derive(Resource)]
pub struct PhongRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    target: TargetFormat,
    color_mode: ColorMode,
    lighting: Lighting,
    shader: wgpu::ShaderModule,
    globals_layout: wgpu::BindGroupLayout,
    globals_buffer: wgpu::Buffer,
    globals_bind_group: wgpu::BindGroup,
    object_layout: wgpu::BindGroupLayout,
    objects: ObjectSlots,
    texture_layout: Option<wgpu::BindGroupLayout>,
    sampler: Option<wgpu::Sampler>,
    textures: Vec<(Arc<TextureImage>, wgpu::BindGroup)>,
    meshes: Vec<GpuMesh>,
    pipelines: HashMap<Variant, wgpu::RenderPipeline>,
    stats: UploadStats,
    /// Made since the last upload: the next one takes everything in the World, not just what
    /// changed (a resource's own added flag does not survive `World::resource_scope`).
    fresh: bool,
}

/// The per-entity uniform buffer and which entity owns which slot.
struct ObjectSlots {
    stride: u32,
    capacity: u32,
    buffer: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    slot_of: HashMap<Entity, u32>,
    free: Vec<u32>,
}

impl PhongRenderer {
    pub fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        target: TargetFormat,
        color_mode: ColorMode,
    ) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("phong.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let uniform_entry = |dynamic| wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: dynamic,
                min_binding_size: None,
            },
            count: None,
        };
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[uniform_entry(false)],
        });
        let object_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object"),
            entries: &[uniform_entry(true)],
        });
        let globals_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<GlobalsRaw>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals_buffer.as_entire_binding(),
            }],
        });
        let stride = (std::mem::size_of::<ObjectRaw>() as u32)
            .next_multiple_of(device.limits().min_uniform_buffer_offset_alignment);
        let objects = ObjectSlots::new(device, &object_layout, stride, INITIAL_OBJECT_SLOTS);
        Self {
            device: device.clone(),
            queue: queue.clone(),
            target,
            color_mode,
            lighting: Lighting::default(),
            shader,
            globals_layout,
            globals_buffer,
            globals_bind_group,
            object_layout,
            objects,
            texture_layout: None,
            sampler: None,
            textures: Vec::new(),
            meshes: Vec::new(),
            pipelines: HashMap::new(),
            stats: UploadStats::default(),
            fresh: true,
        }
    }

    /// Chooses where lighting is evaluated; before the first draw, as pipelines are built then.
    pub fn with_lighting(mut self, lighting: Lighting) -> Self {
        self.lighting = lighting;
        self.pipelines.clear();
        self
    }

    /// How many pipelines exist: one per variant the scene has drawn.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.len()
    }

    pub fn upload_stats(&self) -> UploadStats {
        self.stats
    }

    /// Whether any texture has been uploaded or its bind group layout built.
    pub fn has_texture_resources(&self) -> bool {
        self.texture_layout.is_some() || !self.textures.is_empty()
    }

    fn sync_meshes(&mut self, meshes: &Meshes) {
        self.meshes.truncate(meshes.0.len());
        for (i, mesh) in meshes.0.iter().enumerate() {
            if self
                .meshes
                .get(i)
                .is_some_and(|m| Arc::ptr_eq(&m.source, mesh))
            {
                continue;
            }
            let upload = GpuMesh {
                source: mesh.clone(),
                vertices: self
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("mesh vertices"),
                        contents: bytemuck::cast_slice(&mesh.vertices),
                        usage: wgpu::BufferUsages::VERTEX,
                    }),
                indices: self
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("mesh indices"),
                        contents: bytemuck::cast_slice(&mesh.indices),
                        usage: wgpu::BufferUsages::INDEX,
                    }),
                index_count: mesh.indices.len() as u32,
            };
            self.stats.meshes += 1;
            if i < self.meshes.len() {
                self.meshes[i] = upload;
            } else {
                self.meshes.push(upload);
            }
        }
    }

    fn sync_textures(&mut self, textures: &Textures) {
        self.textures.truncate(textures.0.len());
        for (i, image) in textures.0.iter().enumerate() {
            if self
                .textures
                .get(i)
                .is_some_and(|(t, _)| Arc::ptr_eq(t, image))
            {
                continue;
            }
            let bind_group = self.upload_texture(image);
            self.stats.textures += 1;
            if i < self.textures.len() {
                self.textures[i] = (image.clone(), bind_group);
            } else {
                self.textures.push((image.clone(), bind_group));
            }
        }
    }

    fn upload_texture(&mut self, image: &TextureImage) -> wgpu::BindGroup {
        let format = eight_bit_format(self.color_mode);
        let texture = self.device.create_texture_with_data(
            &self.queue,
            &wgpu::TextureDescriptor {
                label: Some("diffuse texture"),
                size: wgpu::Extent3d {
                    width: image.width,
                    height: image.height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            },
            wgpu::util::TextureDataOrder::LayerMajor,
            &image.rgba,
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let device = &self.device;
        let sampler = self.sampler.get_or_insert_with(|| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("diffuse sampler"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::Repeat,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                ..Default::default()
            })
        });
        let layout = self
            .texture_layout
            .get_or_insert_with(|| texture_layout(device));
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("diffuse texture"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        })
    }

    fn pipeline(&mut self, variant: Variant) -> &wgpu::RenderPipeline {
        if !self.pipelines.contains_key(&variant) {
            let pipeline = self.build_pipeline(variant);
            self.pipelines.insert(variant, pipeline);
        }
        &self.pipelines[&variant]
    }

    fn build_pipeline(&mut self, variant: Variant) -> wgpu::RenderPipeline {
        let device = &self.device;
        let texture_layout = match variant {
            Variant::Untextured => None,
            Variant::Textured => Some(
                &*self
                    .texture_layout
                    .get_or_insert_with(|| texture_layout(device)),
            ),
        };
        let layouts = [
            Some(&self.globals_layout),
            Some(&self.object_layout),
            texture_layout,
        ];
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("phong"),
            bind_group_layouts: if texture_layout.is_some() {
                &layouts
            } else {
                &layouts[..2]
            },
            immediate_size: 0,
        });
        let (vertex_entry, fragment_entry) = match (self.lighting, variant) {
            (Lighting::PerFragment, Variant::Untextured) => ("vs_main", "fs_untextured"),
            (Lighting::PerFragment, Variant::Textured) => ("vs_main", "fs_textured"),
            (Lighting::PerVertex, Variant::Untextured) => ("vs_gouraud", "fs_gouraud_untextured"),
            (Lighting::PerVertex, Variant::Textured) => ("vs_gouraud", "fs_gouraud_textured"),
        };
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(fragment_entry),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &self.shader,
                entry_point: Some(vertex_entry),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2],
                })],
            },
            // Two-sided: nothing is culled, the shader turns back faces' normals around.
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                front_face: wgpu::FrontFace::Ccw,
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                // Reversed Z (near at depth 1, far at 0): see `Camera::projection`.
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: self.target.sample_count,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &self.shader,
                entry_point: Some(fragment_entry),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: self.target.color,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        })
    }

    /// Records the pass into `encoder`; `frame`'s views match [`Self::target`].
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
        if let Some(camera) = &camera {
            let mut lights = world.query::<(&Light, &Transform)>();
            let globals = GlobalsRaw::new(
                camera,
                aspect,
                lights.iter(world).map(|(l, t)| (l, t.translation)),
            );
            self.queue
                .write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));
        }

        let mut draws: Vec<(Variant, Option<u32>, u32, u32)> = world
            .query::<(Entity, &MeshId, &WorldMatrices, &Surface)>()
            .iter(world)
            .filter(|(_, _, matrices, _)| camera.is_some() && matrices.0.is_ok())
            .filter_map(|(entity, mesh, _, surface)| {
                let slot = *self.objects.slot_of.get(&entity)?;
                let texture = surface.texture.map(|t| t.0);
                let variant = if texture.is_some() {
                    Variant::Textured
                } else {
                    Variant::Untextured
                };
                Some((variant, texture, mesh.0, slot))
            })
            .collect();
        draws.sort_unstable();
        for variant in [Variant::Untextured, Variant::Textured] {
            if draws.iter().any(|d| d.0 == variant) {
                self.pipeline(variant);
            }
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
        let mut bound: Option<(Variant, Option<u32>)> = None;
        for (variant, texture, mesh, slot) in draws {
            if bound.map(|b| b.0) != Some(variant) {
                pass.set_pipeline(&self.pipelines[&variant]);
            }
            if let Some(t) = texture.filter(|_| bound != Some((variant, texture))) {
                pass.set_bind_group(2, &self.textures[t as usize].1, &[]);
            }
            bound = Some((variant, texture));
            let mesh = &self.meshes[mesh as usize];
            pass.set_bind_group(1, &self.objects.bind_group, &[slot * self.objects.stride]);
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.index_count, 0, 0..1);
        }
    }
}

fn texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("diffuse texture"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

impl ObjectSlots {
    fn new(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        stride: u32,
        capacity: u32,
    ) -> Self {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("objects"),
            size: u64::from(stride) * u64::from(capacity),
            usage: wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("objects"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &buffer,
                    offset: 0,
                    size: wgpu::BufferSize::new(std::mem::size_of::<ObjectRaw>() as u64),
                }),
            }],
        });
        Self {
            stride,
            capacity,
            buffer,
            bind_group,
            slot_of: HashMap::new(),
            free: Vec::new(),
        }
    }

    fn next_free(&mut self) -> u32 {
        self.free.pop().unwrap_or(self.slot_of.len() as u32)
    }
}

/// Entities whose uniform slot is out of date.
type ObjectChanged = Or<(Changed<WorldMatrices>, Changed<Surface>)>;

/// Uploads meshes the renderer has not seen (all of them after a reload replaces the list).
/// A renderer inserted after the scene (a new one for a new colour mode) starts empty and takes
/// everything.
pub fn upload_meshes(mut renderer: ResMut<PhongRenderer>, meshes: Res<Meshes>) {
    if meshes.is_changed() || renderer.fresh {
        renderer.sync_meshes(&meshes);
    }
}

/// Uploads textures the renderer has not seen; an untextured scene has none and builds nothing.
pub fn upload_textures(mut renderer: ResMut<PhongRenderer>, textures: Res<Textures>) {
    if (textures.is_changed() || renderer.fresh) && !textures.0.is_empty() {
        renderer.sync_textures(&textures);
    }
}

/// Writes the uniform slot of every entity whose matrices or material changed, and frees the
/// slots of entities that went away. Runs after the mesh and texture uploads, which read
/// `fresh` before this clears it. The buffer grows by doubling, copying what it held.
pub fn upload_objects(
    mut renderer: ResMut<PhongRenderer>,
    changed: Query<(Entity, &WorldMatrices, &Surface), ObjectChanged>,
    all: Query<(Entity, &WorldMatrices, &Surface)>,
    mut removed: RemovedComponents<MeshId>,
) {
    let everything = std::mem::take(&mut renderer.fresh);
    let renderer = &mut *renderer;
    let objects = &mut renderer.objects;
    for entity in removed.read() {
        if let Some(slot) = objects.slot_of.remove(&entity) {
            objects.free.push(slot);
        }
    }
    // One of the two, chosen without a boxed iterator: `take(0)` stops before the first item.
    let limit = |on: bool| if on { usize::MAX } else { 0 };
    let to_write = all
        .iter()
        .take(limit(everything))
        .chain(changed.iter().take(limit(!everything)));
    for (entity, matrices, surface) in to_write {
        let Ok(matrices) = &matrices.0 else {
            continue;
        };
        let slot = match objects.slot_of.get(&entity) {
            Some(&slot) => slot,
            None => {
                let slot = objects.next_free();
                objects.slot_of.insert(entity, slot);
                slot
            }
        };
        if slot >= objects.capacity {
            objects.grow(
                &renderer.device,
                &renderer.queue,
                &renderer.object_layout,
                slot + 1,
            );
        }
        let raw = ObjectRaw::new(matrices, surface);
        renderer.stats.object_slots += 1;
        renderer.queue.write_buffer(
            &objects.buffer,
            u64::from(slot) * u64::from(objects.stride),
            bytemuck::bytes_of(&raw),
        );
    }
}

impl ObjectSlots {
    fn grow(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layout: &wgpu::BindGroupLayout,
        needed: u32,
    ) {
        let capacity = needed.next_power_of_two().max(self.capacity * 2);
        let grown = ObjectSlots::new(device, layout, self.stride, capacity);
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.buffer, 0, &grown.buffer, 0, self.buffer.size());
        queue.submit([encoder.finish()]);
        self.capacity = grown.capacity;
        self.buffer = grown.buffer;
        self.bind_group = grown.bind_group;
    }
}
