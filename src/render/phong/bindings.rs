//! What the pass's pipelines read, and how it is laid out: the vertex buffers (vertex, vertex
//! colour, tangent, instance) and the bind group layouts of the maps and of the shadow maps.

use std::sync::OnceLock;

use crate::core::material::MapRole;
use crate::core::mesh::Vertex;
use crate::render::gpu_types::InstanceRaw;

/// The vertex buffer as an untextured draw reads it: position and normal, the uv left out.
pub(super) fn untextured_vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 2] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

/// The vertex buffer: position, normal, uv, as `core::mesh::Vertex` lays them out.
pub(super) fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 3] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

/// The arena's colour buffer: one colour a vertex, beside the vertex buffer (slot 2).
pub(super) fn color_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![12 => Float32x3];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<[f32; 3]>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

/// The arena's tangent buffer: one tangent a vertex, with its bitangent's sign (slot 3).
pub(super) fn tangent_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![13 => Float32x4];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<[f32; 4]>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

/// The instance buffer: each instance's entity, as `InstanceRaw` lays it out.
pub(super) fn instance_layout() -> wgpu::VertexBufferLayout<'static> {
    static ATTRIBUTES: OnceLock<[wgpu::VertexAttribute; 6]> = OnceLock::new();
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<InstanceRaw>() as u64,
        step_mode: wgpu::VertexStepMode::Instance,
        attributes: ATTRIBUTES.get_or_init(|| InstanceRaw::attributes(3)),
    }
}

/// Group 3 of a scene with shadows: as the main pass reads it, the maps (0), their comparison
/// sampler (1) and the light matrices (2); as the shadow pass reads it, the matrices and the
/// index of the layer it draws into (3), picked by dynamic offset.
pub(super) fn shadow_layouts(device: &wgpu::Device) -> [wgpu::BindGroupLayout; 2] {
    let matrices = wgpu::BindGroupLayoutEntry {
        binding: 2,
        visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let main_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("shadow maps"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Depth,
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                count: None,
            },
            matrices,
        ],
    });
    let pass_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("shadow pass"),
        entries: &[
            matrices,
            wgpu::BindGroupLayoutEntry {
                binding: 3,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: None,
                },
                count: None,
            },
        ],
    });
    [main_layout, pass_layout]
}

/// Where a map is bound in the maps group (the shader's group 2), its sampler at
/// [`MAP_SAMPLER_BINDING`].
pub(super) fn map_binding(role: MapRole) -> u32 {
    match role {
        MapRole::Diffuse => 0,
        MapRole::Specular => 2,
        MapRole::Emission => 3,
        MapRole::Alpha => 4,
        MapRole::Normal => 5,
    }
}

pub(super) const MAP_SAMPLER_BINDING: u32 = 1;

/// The maps, each at its [`map_binding`], and their sampler.
pub(super) fn texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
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
    let mut entries = MapRole::ALL.map(|role| image(map_binding(role))).to_vec();
    entries.push(wgpu::BindGroupLayoutEntry {
        binding: MAP_SAMPLER_BINDING,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
        count: None,
    });
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("maps"),
        entries: &entries,
    })
}
