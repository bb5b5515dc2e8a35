//! The bare program `phong bench frame` holds the engine's frame to: the least a wgpu program
//! must do to draw a scene's triangles with its lights and materials, sharing no shader, layout
//! or pipeline code with the engine. One vertex buffer (position relative to the eye, normal,
//! material index) and one index buffer, every part moved into place on the CPU; one pipeline
//! whose WGSL is written for this scene alone: its light and material counts and its specular
//! model as constants; one draw call.
//!
//! It draws what the engine draws for untextured scenes without shadows (light markers
//! included); for others it says why it cannot, and the table shows no ratio.

use std::fmt::Write as _;
use std::time::Instant;

use glam::{DVec3, Vec3};
use wgpu::util::DeviceExt;

use super::ms;
use crate::core::lighting::Shading;
use crate::core::transform::Transform;
use crate::ecs::components::{
    Camera, Light, LightKind, MeshId, Meshes, SceneLook, Surface, WorldMatrices,
};
use crate::render::{Gpu, TargetFormat};

/// The bare program for one scene, ready to draw frames.
pub struct Bare {
    pipeline: wgpu::RenderPipeline,
    uniforms: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    targets: Targets,
    background: wgpu::Color,
}

/// One vertex: where it is relative to the eye, its normal in the world, its material.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct BareVertex {
    position: [f32; 3],
    normal: [f32; 3],
    material: u32,
}

/// A material as the shader's four vec4s: ambient, diffuse, specular with the shininess in w,
/// emission.
type BareMaterial = [[f32; 4]; 4];

/// Every drawn part's triangles, moved into place on the CPU, and each distinct material once.
struct Triangles {
    vertices: Vec<BareVertex>,
    indices: Vec<u32>,
    materials: Vec<BareMaterial>,
}

/// What a frame draws into: the colour target (multisampled where the target is), the
/// single-sample texture it resolves to and that is read back, and the depth buffer.
struct Targets {
    colour: wgpu::TextureView,
    resolve: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    resolved: wgpu::Texture,
}

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl Bare {
    /// The bare program for what `world` holds, drawn at `size` into `target`; why not, for a
    /// scene it does not draw (textures, shadows).
    pub fn new(
        gpu: &Gpu,
        world: &mut bevy_ecs::world::World,
        target: TargetFormat,
        size: (u32, u32),
    ) -> Result<Self, String> {
        let camera = world
            .query::<&Camera>()
            .iter(world)
            .next()
            .copied()
            .ok_or("the scene has no camera")?;
        let look = world
            .get_resource::<SceneLook>()
            .copied()
            .unwrap_or_default();
        let lights: Vec<(Light, DVec3)> = world
            .query::<(&Light, &Transform)>()
            .iter(world)
            .map(|(light, transform)| (*light, transform.translation))
            .collect();
        if lights.iter().any(|(light, _)| light.shadows) {
            return Err("it casts no shadows".into());
        }
        let triangles = Triangles::gather(world, camera.eye)?;
        let device = &gpu.device;
        let vectors = uniform_vectors(&camera, &lights, &triangles.materials, size);
        let (layout, uniforms) = uniform_group(device, &vectors);
        let source = shader(lights.len(), triangles.materials.len(), look.shading);
        let background = look.background.as_dvec3();
        Ok(Self {
            pipeline: pipeline(device, &layout, source, target),
            uniforms,
            vertices: buffer(
                device,
                bytemuck::cast_slice(&triangles.vertices),
                wgpu::BufferUsages::VERTEX,
            ),
            indices: buffer(
                device,
                bytemuck::cast_slice(&triangles.indices),
                wgpu::BufferUsages::INDEX,
            ),
            index_count: triangles.indices.len() as u32,
            targets: Targets::new(device, target, size),
            background: wgpu::Color {
                r: background.x,
                g: background.y,
                b: background.z,
                a: 1.0,
            },
        })
    }

    fn record(&self, gpu: &Gpu) -> wgpu::CommandEncoder {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("bare"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &self.targets.colour,
                    depth_slice: None,
                    resolve_target: self.targets.resolve.as_ref(),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(self.background),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.targets.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.uniforms, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.index_count, 0, 0..1);
        }
        encoder
    }

    /// One frame: recorded, submitted and waited for, as the engine's timed frame is.
    pub fn frame_ms(&self, gpu: &Gpu) -> anyhow::Result<f64> {
        let started = Instant::now();
        gpu.queue.submit([self.record(gpu).finish()]);
        gpu.device.poll(wgpu::PollType::wait_indefinitely())?;
        Ok(ms(started.elapsed()))
    }

    /// One frame's pixels, to hold the engine's image to.
    pub fn image(&self, gpu: &Gpu) -> anyhow::Result<image::RgbaImage> {
        let encoder = self.record(gpu);
        Ok(crate::render::read_texture(
            &gpu.device,
            &gpu.queue,
            encoder,
            &self.targets.resolved,
        )?)
    }
}

impl Triangles {
    /// The parts `world` draws, their positions relative to `eye`; why not, for a part with
    /// textures or a scene with nothing to draw.
    fn gather(world: &mut bevy_ecs::world::World, eye: DVec3) -> Result<Self, String> {
        let meshes = world.resource::<Meshes>().0.clone();
        let mut materials: Vec<BareMaterial> = Vec::new();
        let (mut vertices, mut indices) = (Vec::new(), Vec::new());
        for (mesh, matrices, surface) in world
            .query::<(&MeshId, &WorldMatrices, &Surface)>()
            .iter(world)
        {
            if !surface.maps.is_empty() {
                return Err("it samples no textures".into());
            }
            let (Ok(matrices), Some(mesh)) = (&matrices.0, meshes.get(mesh.0 as usize)) else {
                continue;
            };
            let m = &surface.material;
            let material = [
                m.ambient.extend(0.0).to_array(),
                m.diffuse.extend(0.0).to_array(),
                m.specular.extend(m.shininess).to_array(),
                m.emission.extend(0.0).to_array(),
            ];
            let index = materials
                .iter()
                .position(|known| *known == material)
                .unwrap_or_else(|| {
                    materials.push(material);
                    materials.len() - 1
                }) as u32;
            let first = vertices.len() as u32;
            let normal_matrix = matrices.linear_f64().inverse().transpose();
            vertices.extend(mesh.vertices.iter().map(|v| {
                let position = matrices.linear.as_dmat3() * Vec3::from(v.position).as_dvec3()
                    + matrices.translation
                    - eye;
                BareVertex {
                    position: position.as_vec3().to_array(),
                    normal: (normal_matrix * Vec3::from(v.normal).as_dvec3())
                        .as_vec3()
                        .to_array(),
                    material: index,
                }
            }));
            // A mirroring transform turns the winding round: turned back, so front faces stay
            // front faces as the model has them.
            for triangle in mesh.indices.chunks_exact(3) {
                let [a, b, c] = [triangle[0], triangle[1], triangle[2]].map(|i| first + i);
                indices.extend(if matrices.mirrored {
                    [a, c, b]
                } else {
                    [a, b, c]
                });
            }
        }
        if indices.is_empty() {
            return Err("the scene draws nothing".into());
        }
        Ok(Self {
            vertices,
            indices,
            materials,
        })
    }
}

impl Targets {
    fn new(device: &wgpu::Device, target: TargetFormat, size: (u32, u32)) -> Self {
        let texture = |label, format, samples, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let resolved = texture(
            "bare colour",
            target.color,
            1,
            attachment | wgpu::TextureUsages::COPY_SRC,
        );
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let (colour, resolve) = if target.sample_count > 1 {
            let multisampled = texture("bare msaa", target.color, target.sample_count, attachment);
            (view(&multisampled), Some(view(&resolved)))
        } else {
            (view(&resolved), None)
        };
        let depth = view(&texture(
            "bare depth",
            DEPTH_FORMAT,
            target.sample_count,
            attachment,
        ));
        Self {
            colour,
            resolve,
            depth,
            resolved,
        }
    }
}

fn buffer(device: &wgpu::Device, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("bare"),
        contents,
        usage,
    })
}

/// The shader's uniforms: view_proj, then each light's seven vec4s, then each material's four.
fn uniform_vectors(
    camera: &Camera,
    lights: &[(Light, DVec3)],
    materials: &[BareMaterial],
    size: (u32, u32),
) -> Vec<[f32; 4]> {
    let aspect = size.0 as f32 / size.1 as f32;
    let mut vectors: Vec<[f32; 4]> = (camera.projection(aspect) * camera.view_rotation())
        .to_cols_array_2d()
        .to_vec();
    for (light, at) in lights {
        vectors.extend(light_vectors(light, *at - camera.eye));
    }
    for material in materials {
        vectors.extend(material);
    }
    vectors
}

/// The one bind group, of one uniform buffer holding `vectors`, and its layout.
fn uniform_group(
    device: &wgpu::Device,
    vectors: &[[f32; 4]],
) -> (wgpu::BindGroupLayout, wgpu::BindGroup) {
    let uniform_buffer = buffer(
        device,
        bytemuck::cast_slice(vectors),
        wgpu::BufferUsages::UNIFORM,
    );
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("bare"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        }],
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("bare"),
        layout: &layout,
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform_buffer.as_entire_binding(),
        }],
    });
    (layout, group)
}

/// The one pipeline: `source`'s WGSL over [`BareVertex`]es, into `target`.
fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    source: String,
    target: TargetFormat,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("bare"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("bare"),
        bind_group_layouts: &[Some(layout)],
        immediate_size: 0,
    });
    let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("bare"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<BareVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        // Reversed Z, as the engine's camera projects.
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Greater),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: target.sample_count,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(target.color.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A light as the shader's seven vec4s: position relative to the eye (w 1) or the direction
/// travelled (w 0); ambient; diffuse; specular; falloff's constant, linear and quadratic terms
/// (w 1 where it falls off); a spot's axis (w 1 for a spot); its cos(inner) and cos(outer).
fn light_vectors(light: &Light, from_eye: DVec3) -> [[f32; 4]; 7] {
    let at = from_eye.as_vec3().extend(1.0);
    let falls =
        |attenuation: Option<Vec3>| attenuation.map_or([0.0; 4], |a| a.extend(1.0).to_array());
    let (position, falloff, axis, cone) = match light.kind {
        LightKind::Point { attenuation } => (at, falls(attenuation), [0.0; 4], [0.0; 4]),
        LightKind::Directional { direction } => {
            (direction.extend(0.0), [0.0; 4], [0.0; 4], [0.0; 4])
        }
        LightKind::Spot {
            direction,
            cos_inner,
            cos_outer,
            attenuation,
        } => (
            at,
            falls(attenuation),
            direction.extend(1.0).to_array(),
            [cos_inner, cos_outer, 0.0, 0.0],
        ),
    };
    [
        position.to_array(),
        light.ambient.extend(0.0).to_array(),
        light.diffuse.extend(0.0).to_array(),
        light.specular.extend(0.0).to_array(),
        falloff,
        axis,
        cone,
    ]
}

/// The WGSL of a scene with `lights` lights and `materials` materials, its specular term the
/// one `shading` names.
fn shader(lights: usize, materials: usize, shading: Shading) -> String {
    let mut out = String::new();
    let _ = write!(
        out,
        "const LIGHTS: u32 = {lights}u;\nconst MATERIALS: u32 = {materials}u;\nconst BLINN: bool = {};\n",
        shading == Shading::BlinnPhong
    );
    out.push_str(BARE_SHADER);
    out
}

const BARE_SHADER: &str = r#"
struct Light {
    position: vec4<f32>,
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    specular: vec4<f32>,
    falloff: vec4<f32>,
    axis: vec4<f32>,
    cone: vec4<f32>,
}
struct Material {
    ambient: vec4<f32>,
    diffuse: vec4<f32>,
    specular: vec4<f32>,
    emission: vec4<f32>,
}
struct Uniforms {
    view_proj: mat4x4<f32>,
    lights: array<Light, LIGHTS>,
    materials: array<Material, MATERIALS>,
}
@group(0) @binding(0) var<uniform> u: Uniforms;

struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) @interpolate(flat) material: u32,
}

@vertex
fn vs(@location(0) position: vec3<f32>, @location(1) normal: vec3<f32>, @location(2) material: u32) -> Out {
    var out: Out;
    out.clip = u.view_proj * vec4<f32>(position, 1.0);
    out.position = position;
    out.normal = normal;
    out.material = material;
    return out;
}

@fragment
fn fs(in: Out, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let m = u.materials[in.material];
    let v = normalize(-in.position);
    var n = normalize(in.normal);
    if (!front) { n = -n; }
    var colour = m.emission.rgb;
    for (var i = 0u; i < LIGHTS; i++) {
        let light = u.lights[i];
        var l = -light.position.xyz;
        var falloff = 1.0;
        var cone = 1.0;
        if (light.position.w == 1.0) {
            let to_light = light.position.xyz - in.position;
            let d = length(to_light);
            l = to_light / d;
            if (light.falloff.w == 1.0) {
                falloff = 1.0 / (light.falloff.x + light.falloff.y * d + light.falloff.z * d * d);
            }
            if (light.axis.w == 1.0) {
                let width = max(light.cone.x - light.cone.y, 1e-7);
                cone = clamp((dot(-l, light.axis.xyz) - light.cone.y) / width, 0.0, 1.0);
            }
        }
        var highlight = 0.0;
        if (BLINN) {
            highlight = max(dot(n, normalize(l + v)), 0.0);
        } else {
            highlight = max(dot(reflect(-l, n), v), 0.0);
        }
        var specular = 1.0;
        if (m.specular.w != 0.0) {
            specular = pow(highlight, m.specular.w);
        }
        colour += falloff * (light.ambient.rgb * m.ambient.rgb
            + cone * (light.diffuse.rgb * m.diffuse.rgb * max(dot(n, l), 0.0)
            + light.specular.rgb * m.specular.rgb * specular));
    }
    return vec4<f32>(colour, 1.0);
}
"#;
