//! The pass's bind group layouts and its pipelines, built on first use: an untextured scene never
//! builds the textured pipeline, nor the texture bind group layout.

use crate::core::mesh::Vertex;
use crate::render::Gpu;
use crate::render::target::{DEPTH_FORMAT, TargetFormat};
use crate::scene::MAX_LIGHTS;

const SHADER: &str = include_str!("../../../shaders/phong.wgsl");

/// The shader as the device gets it: the WGSL file after the constants only Rust defines.
pub(crate) fn shader_source() -> String {
    format!("const MAX_LIGHTS: u32 = {MAX_LIGHTS}u;\n{SHADER}")
}

/// Draws with the textured pipeline or the plain one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(super) enum Variant {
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

pub(super) struct Pipelines {
    target: TargetFormat,
    lighting: Lighting,
    shader: wgpu::ShaderModule,
    /// Group 0: the camera and lights.
    pub globals_layout: wgpu::BindGroupLayout,
    /// Group 1: one entity's slot, at a dynamic offset.
    pub object_layout: wgpu::BindGroupLayout,
    /// Group 2: the maps (diffuse, specular, emission) and their sampler; made with the first
    /// textured upload or draw.
    texture_layout: Option<wgpu::BindGroupLayout>,
    /// By variant; one the device refused keeps its error, so it is reported once, not every
    /// frame.
    built: [Option<Result<wgpu::RenderPipeline, String>>; 2],
}

impl Pipelines {
    pub fn new(device: &wgpu::Device, target: TargetFormat) -> Self {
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
        Self {
            target,
            lighting: Lighting::default(),
            shader: device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("phong.wgsl"),
                source: wgpu::ShaderSource::Wgsl(shader_source().into()),
            }),
            globals_layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("globals"),
                entries: &[uniform_entry(false)],
            }),
            object_layout: device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("object"),
                entries: &[uniform_entry(true)],
            }),
            texture_layout: None,
            built: Default::default(),
        }
    }

    /// Chooses where lighting is evaluated, dropping pipelines built for the other choice.
    pub fn set_lighting(&mut self, lighting: Lighting) {
        self.lighting = lighting;
        self.built = Default::default();
    }

    pub fn count(&self) -> usize {
        self.built.iter().flatten().count()
    }

    pub fn has_texture_layout(&self) -> bool {
        self.texture_layout.is_some()
    }

    pub fn texture_layout(&mut self, device: &wgpu::Device) -> &wgpu::BindGroupLayout {
        self.texture_layout
            .get_or_insert_with(|| texture_layout(device))
    }

    /// Builds the pipeline for `variant` unless it was tried; returns the device's error if
    /// it is tried now and refused.
    pub fn prepare(&mut self, gpu: &Gpu, variant: Variant) -> Option<String> {
        if self.built[variant as usize].is_some() {
            return None;
        }
        let pipeline = gpu.scoped(|| self.build(&gpu.device, variant));
        let error = pipeline.as_ref().err().cloned();
        self.built[variant as usize] = Some(pipeline);
        error.map(|e| format!("the {variant:?} pipeline: {e}"))
    }

    /// A pipeline [`Self::prepare`] has built, `None` where the device refused it.
    pub fn get(&self, variant: Variant) -> Option<&wgpu::RenderPipeline> {
        self.built[variant as usize].as_ref()?.as_ref().ok()
    }

    fn build(&mut self, device: &wgpu::Device, variant: Variant) -> wgpu::RenderPipeline {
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
}

/// The maps: diffuse (0), their sampler (1), specular (2), emission (3).
fn texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let image = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("maps"),
        entries: &[
            image(0),
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
            image(2),
            image(3),
        ],
    })
}
