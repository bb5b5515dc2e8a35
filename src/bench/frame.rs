//! Frame cost: the engine's frame against a bare path drawing the same triangles with the same
//! shader, camera, lights, size and samples from one vertex buffer, with one draw and no ECS.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use wgpu::util::DeviceExt;

use super::{many_parts_obj, ms, percentile};
use crate::core::mesh::{MeshData, Vertex};
use crate::core::transform::{DrawMatrices, Transform};
use crate::ecs::components::{Camera, Light, MeshId, Meshes, SceneLook, Surface, WorldMatrices};
use crate::render::gpu_types::{GlobalsRaw, MaterialRaw, ObjectRaw};
use crate::render::{Gpu, OffscreenTarget, PhongRenderer, RenderSettings, SceneRenderer};

/// For each scene (the built-in default when none is given, and [`many_parts_obj`] of `parts`
/// cubes unless 0), `frames` frames of the engine and of the one-draw path, taken in turns,
/// each timed from recording to the GPU's end; p50s.
pub fn frame_cost(scenes: &[PathBuf], parts: usize, frames: usize) -> anyhow::Result<String> {
    let gpu = Gpu::headless()?;
    let settings = RenderSettings::sized(800, 600, 4);
    let mut scenes: Vec<(PathBuf, String)> = scenes
        .iter()
        .map(|path| (path.clone(), path.display().to_string()))
        .collect();
    if scenes.is_empty() {
        let builtin = crate::assets::source::builtin_scene_path();
        scenes.push((builtin, "built-in Cornell box".into()));
    }
    let dir = tempfile::tempdir()?;
    if parts > 0 {
        let generated = dir.path().join("parts.obj");
        std::fs::write(&generated, many_parts_obj(parts))?;
        scenes.push((generated, format!("generated, {parts} parts")));
    }
    let mut out = format!(
        "frame cost: 800x600 4x MSAA on {}, p50 of {frames} frames each\n\
         engine = systems + uploads + recording + submit + GPU; one-draw = the same triangles,\n\
         shader, camera and lights from one vertex buffer in one draw, no ECS (the baseline);\n\
         each scene drawn with multi-draws, then with a draw call per batch\n\n\
         | scene | entities | triangles | draw calls | engine CPU ms | engine ms | one-draw ms | engine / one-draw |\n\
         | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        gpu.describe()
    );
    for (path, shown) in &scenes {
        let scene = crate::assets::load_scene(path).map_err(|e| anyhow::anyhow!("{e}"))?;
        let ways: &[bool] = if gpu.has_multi_draw() {
            &[true, false]
        } else {
            &[false]
        };
        for &multi_draw in ways {
            let settings = RenderSettings {
                multi_draw,
                ..settings
            };
            let mut renderer = SceneRenderer::new(gpu.clone(), &scene, settings)?;
            renderer.render()?;
            let one_draw = OneDraw::new(&mut renderer)?;
            let (mut engine_cpu, mut engine, mut bare) = (Vec::new(), Vec::new(), Vec::new());
            for _ in 0..frames {
                let timing = renderer.draw_and_wait()?;
                engine_cpu.push(ms(timing.cpu));
                engine.push(ms(timing.wall));
                bare.push(one_draw.frame_ms(&gpu)?);
            }
            let entities = renderer
                .world
                .query::<&MeshId>()
                .iter(&renderer.world)
                .count();
            let draw_calls = renderer.world.resource::<PhongRenderer>().draw_calls();
            let (engine, bare) = (percentile(&engine, 50.0), percentile(&bare, 50.0));
            let _ = writeln!(
                out,
                "| {shown} | {entities} | {} | {draw_calls} | {:.2} | {engine:.1} | {bare:.1} | {:.2} |",
                one_draw.index_count / 3,
                percentile(&engine_cpu, 50.0),
                engine / bare
            );
        }
    }
    Ok(out)
}

/// The p50 of `frames` one-draw frames of what `renderer` drew last; `None` for an empty scene.
pub(super) fn one_draw_frame_ms(
    renderer: &mut SceneRenderer,
    frames: usize,
) -> anyhow::Result<Option<f64>> {
    let one_draw = OneDraw::new(renderer)?;
    if one_draw.index_count == 0 {
        return Ok(None);
    }
    let times = (0..frames.max(1))
        .map(|_| one_draw.frame_ms(&renderer.gpu))
        .collect::<anyhow::Result<Vec<f64>>>()?;
    Ok(Some(percentile(&times, 50.0)))
}

/// The bare path: every drawn part's triangles moved to world space on the CPU, in one vertex
/// buffer, drawn once with the engine's shader as a single object with an identity transform.
struct OneDraw {
    pipeline: wgpu::RenderPipeline,
    globals: wgpu::BindGroup,
    objects: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    instance: wgpu::Buffer,
    index_count: u32,
    target: OffscreenTarget,
    background: wgpu::Color,
}

impl OneDraw {
    /// Built from the World `renderer` draws, as it stands: its camera, lights and parts.
    fn new(renderer: &mut SceneRenderer) -> anyhow::Result<Self> {
        let (format, size) = (renderer.target_format(), renderer.size());
        let world = &mut renderer.world;
        let device = &renderer.gpu.device;
        let camera = world
            .query::<&Camera>()
            .iter(world)
            .next()
            .copied()
            .ok_or_else(|| anyhow::anyhow!("the scene has no camera"))?;
        let lights: Vec<(Light, glam::DVec3)> = world
            .query::<(&Light, &Transform)>()
            .iter(world)
            .map(|(light, transform)| (*light, transform.translation))
            .collect();
        let look = world
            .get_resource::<SceneLook>()
            .copied()
            .unwrap_or_default();
        let globals = GlobalsRaw::new(
            &camera,
            size.0 as f32 / size.1 as f32,
            look.shading,
            lights.iter().map(|(light, at)| (light, *at, None)),
        );
        let meshes = world.resource::<Meshes>().0.clone();
        let mut merged = MeshData::default();
        let mut first_surface = None;
        for (mesh, matrices, surface) in world
            .query::<(&MeshId, &WorldMatrices, &Surface)>()
            .iter(world)
        {
            let (Ok(matrices), Some(mesh)) = (&matrices.0, meshes.get(mesh.0 as usize)) else {
                continue;
            };
            first_surface.get_or_insert_with(|| surface.clone());
            append_in_world(&mut merged, mesh, matrices);
        }
        let surface = first_surface.ok_or_else(|| anyhow::anyhow!("the scene draws nothing"))?;
        let object = ObjectRaw::new(&DrawMatrices::of(&Transform::default())?, 0);
        let material = MaterialRaw::new(&surface);

        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("one-draw phong.wgsl"),
            source: wgpu::ShaderSource::Wgsl(crate::render::phong::shader_source().into()),
        });
        // A group of buffers, one binding each, from their types and contents.
        let group_of = |buffers: &[(wgpu::BufferBindingType, &[u8])]| {
            let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..)
                .zip(buffers)
                .map(|(binding, &(ty, _))| wgpu::BindGroupLayoutEntry {
                    binding,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                })
                .collect();
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: None,
                entries: &entries,
            });
            let buffers: Vec<wgpu::Buffer> = buffers
                .iter()
                .map(|&(ty, contents)| {
                    let usage = match ty {
                        wgpu::BufferBindingType::Uniform => wgpu::BufferUsages::UNIFORM,
                        _ => wgpu::BufferUsages::STORAGE,
                    };
                    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: None,
                        contents,
                        usage,
                    })
                })
                .collect();
            let entries: Vec<wgpu::BindGroupEntry> = (0..)
                .zip(&buffers)
                .map(|(binding, buffer)| wgpu::BindGroupEntry {
                    binding,
                    resource: buffer.as_entire_binding(),
                })
                .collect();
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: None,
                layout: &layout,
                entries: &entries,
            });
            (layout, group)
        };
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let (globals_layout, globals) = group_of(&[(
            wgpu::BufferBindingType::Uniform,
            bytemuck::bytes_of(&globals),
        )]);
        let (objects_layout, objects) = group_of(&[
            (storage, bytemuck::bytes_of(&object)),
            (storage, bytemuck::bytes_of(&material)),
        ]);
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: None,
            bind_group_layouts: &[Some(&globals_layout), Some(&objects_layout)],
            immediate_size: 0,
        });
        let vertex_attributes =
            wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
        let instance_attributes = wgpu::vertex_attr_array![3 => Uint32];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("one draw"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[
                    Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &vertex_attributes,
                    }),
                    Some(wgpu::VertexBufferLayout {
                        array_stride: 4,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes: &instance_attributes,
                    }),
                ],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: crate::render::target::DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: format.sample_count,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_untextured"),
                compilation_options: Default::default(),
                targets: &[Some(format.color.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let buffer = |contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents,
                usage,
            })
        };
        let background = look.background.as_dvec3();
        Ok(Self {
            globals,
            objects,
            pipeline,
            vertices: buffer(
                bytemuck::cast_slice(&merged.vertices),
                wgpu::BufferUsages::VERTEX,
            ),
            indices: buffer(
                bytemuck::cast_slice(&merged.indices),
                wgpu::BufferUsages::INDEX,
            ),
            instance: buffer(bytemuck::bytes_of(&0u32), wgpu::BufferUsages::VERTEX),
            index_count: merged.indices.len() as u32,
            target: OffscreenTarget::new(device, format, size),
            background: wgpu::Color {
                r: background.x,
                g: background.y,
                b: background.z,
                a: 1.0,
            },
        })
    }

    /// One frame: recorded, submitted and waited for, as the engine's timed frame is.
    fn frame_ms(&self, gpu: &Gpu) -> anyhow::Result<f64> {
        let started = Instant::now();
        let views = self.target.views();
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("one draw"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: views.color,
                    depth_slice: None,
                    resolve_target: views.resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(self.background),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: views.depth,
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
            pass.set_bind_group(0, &self.globals, &[]);
            pass.set_bind_group(1, &self.objects, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.set_vertex_buffer(1, self.instance.slice(..));
            pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..self.index_count, 0, 0..1);
        }
        gpu.queue.submit([encoder.finish()]);
        gpu.device.poll(wgpu::PollType::wait_indefinitely())?;
        Ok(ms(started.elapsed()))
    }
}

/// Appends `mesh` as `matrices` place it: positions in world space (rounded to f32 here, where
/// the engine's shader takes them relative to the eye), normals through the normal matrix.
fn append_in_world(merged: &mut MeshData, mesh: &MeshData, matrices: &DrawMatrices) {
    let first = merged.vertices.len() as u32;
    merged.vertices.extend(mesh.vertices.iter().map(|v| {
        let position = matrices.linear.as_dmat3() * glam::Vec3::from(v.position).as_dvec3()
            + matrices.translation;
        Vertex {
            position: position.as_vec3().to_array(),
            normal: (matrices.normal * glam::Vec3::from(v.normal)).to_array(),
            uv: v.uv,
        }
    }));
    merged
        .indices
        .extend(mesh.indices.iter().map(|index| first + index));
}
