//! Frame cost: the engine's frame against an independent bare program drawing the same
//! triangles with the same camera, lights, materials, size and samples (`bare.rs`), and against
//! the same triangles in one draw through the engine's own shader (which shows what the
//! engine's shader costs, not what drawing them costs).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use wgpu::util::DeviceExt;

use super::bare::Bare;
use super::{many_parts_obj, ms, percentile, process_cpu_ms};
use crate::core::mesh::{MeshData, Vertex};
use crate::core::transform::{DrawMatrices, Transform};
use crate::ecs::components::{Camera, Light, MeshId, Meshes, SceneLook, Surface, WorldMatrices};
use crate::render::gpu_types::{GlobalsRaw, InstanceRaw, MaterialRaw};
use crate::render::{
    Gpu, OffscreenTarget, PhongRenderer, RenderSettings, SceneRenderer, TargetFormat,
};

/// For each scene (the built-in default when none is given, and [`many_parts_obj`] of `parts` cubes
/// unless 0), at 4x MSAA and at one sample, `frames` frames of the engine, of the engine-shader
/// one-draw path and of the independent bare program (`bench/bare.rs`), taken in turns, each timed
/// from recording to the GPU's end; p50s. At 4x MSAA the engine is also timed with a draw call per
/// batch where it has multi-draws.
pub fn frame_cost(scenes: &[PathBuf], parts: usize, frames: usize) -> anyhow::Result<String> {
    let gpu = Gpu::headless()?;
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
        "frame cost: 800x600 on {}, p50 of {frames} frames each\n\
         engine = systems + uploads + recording + submit + GPU; bare = an independent wgpu program\n\
         of one vertex buffer, one pipeline and one draw, its shader written for the scene's light\n\
         count (the baseline: it shares no shader, layout or pipeline code with the engine); one-draw = the same triangles\n\
         in one draw through the engine's own shader and layouts; engine / bare in wall time, and\n\
         (in brackets) in the process's CPU time, every thread's, which is the frame's work on a\n\
         software adapter; off = pixels of the engine's image more than 2 levels from the bare one's\n\n\
         | scene | MSAA | draws | entities | triangles | draw calls | engine CPU ms | engine ms | one-draw ms | bare ms | engine / bare | off |\n\
         | --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        gpu.describe()
    );
    for (path, shown) in &scenes {
        let scene = crate::assets::load_scene(path).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut ways = vec![(4, gpu.has_multi_draw())];
        if gpu.has_multi_draw() {
            ways.push((4, false));
        }
        ways.push((1, gpu.has_multi_draw()));
        for (msaa, multi_draw) in ways {
            let settings = RenderSettings {
                multi_draw,
                ..RenderSettings::sized(800, 600, msaa)
            };
            let mut renderer = SceneRenderer::new(gpu.clone(), &scene, settings)?;
            let engine_image = renderer.render()?;
            let one_draw = OneDraw::new(&mut renderer)?;
            let (format, size) = (renderer.target_format(), renderer.size());
            let bare = Bare::new(&gpu, &mut renderer.world, format, size);
            let off = match &bare {
                Ok(bare) => format!("{}", pixels_off(&engine_image, &bare.image(&gpu)?)),
                Err(_) => "—".into(),
            };
            let (mut engine_cpu, mut engine, mut one, mut bare_ms) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            let (mut engine_work, mut bare_work) = (Vec::new(), Vec::new());
            for _ in 0..frames {
                let before = process_cpu_ms();
                let timing = renderer.draw_and_wait()?;
                engine_work.push(process_cpu_ms() - before);
                engine_cpu.push(ms(timing.cpu));
                engine.push(ms(timing.wall));
                one.push(one_draw.frame_ms(&gpu)?);
                if let Ok(bare) = &bare {
                    let before = process_cpu_ms();
                    bare_ms.push(bare.frame_ms(&gpu)?);
                    bare_work.push(process_cpu_ms() - before);
                }
            }
            let entities = renderer
                .world
                .query::<&MeshId>()
                .iter(&renderer.world)
                .count();
            let draw_calls = renderer.world.resource::<PhongRenderer>().draw_calls();
            let engine = percentile(&engine, 50.0);
            let (bare_cell, ratio) = match &bare {
                Ok(_) => {
                    let bare = percentile(&bare_ms, 50.0);
                    let work = percentile(&engine_work, 50.0) / percentile(&bare_work, 50.0);
                    (
                        format!("{bare:.1}"),
                        format!("{:.2} ({work:.2})", engine / bare),
                    )
                }
                Err(why) => (format!("— ({why})"), "—".into()),
            };
            let _ = writeln!(
                out,
                "| {shown} | {msaa} | {} | {entities} | {} | {draw_calls} | {:.2} | {engine:.1} | {:.1} | {bare_cell} | {ratio} | {off} |",
                if multi_draw { "multi" } else { "per batch" },
                one_draw.index_count / 3,
                percentile(&engine_cpu, 50.0),
                percentile(&one, 50.0),
            );
        }
    }
    Ok(out)
}

/// How many pixels differ by more than 2 levels in a channel.
fn pixels_off(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > 2))
        .count()
}

/// The p50 of `frames` one-draw frames of what `renderer` drew last; `None` where the drawn parts
/// have no triangles, an error where nothing is drawn.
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

/// The one-draw path: every drawn part's triangles moved to world space on the CPU, in one vertex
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
            size,
            lights.iter().map(|(light, at)| (light, *at, None)),
        );
        let (merged, surface, solid) = merged_in_world(world)?;
        let instance = InstanceRaw::new(&DrawMatrices::of(&Transform::default())?, 0);
        let material = MaterialRaw::new(&surface);
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let (globals_layout, globals) = buffer_group(
            device,
            &[(
                wgpu::BufferBindingType::Uniform,
                bytemuck::bytes_of(&globals),
            )],
        );
        let (objects_layout, objects) =
            buffer_group(device, &[(storage, bytemuck::bytes_of(&material))]);
        let constants =
            crate::render::phong::shader_constants(lights.iter().map(|(l, _)| l), look.shading);
        let background = look.background.as_dvec3();
        Ok(Self {
            globals,
            objects,
            pipeline: pipeline(
                device,
                [&globals_layout, &objects_layout],
                &constants,
                format,
                solid,
            ),
            vertices: buffer(
                device,
                bytemuck::cast_slice(&merged.vertices),
                wgpu::BufferUsages::VERTEX,
            ),
            indices: buffer(
                device,
                bytemuck::cast_slice(&merged.indices),
                wgpu::BufferUsages::INDEX,
            ),
            instance: buffer(
                device,
                bytemuck::bytes_of(&instance),
                wgpu::BufferUsages::VERTEX,
            ),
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

/// Every drawn part of `world` in one mesh, in world space, and the surface of the first: the
/// one material the single draw has.
/// Every drawn part in world space as one mesh, the first part's surface, and whether every
/// part is solid and unmirrored: then the merged mesh is too, and is drawn front faces only, as
/// the engine draws such parts.
fn merged_in_world(
    world: &mut bevy_ecs::world::World,
) -> anyhow::Result<(MeshData, Surface, bool)> {
    let meshes = world.resource::<Meshes>().0.clone();
    let mut solid_meshes = std::collections::HashMap::new();
    let mut merged = MeshData::default();
    let mut first_surface = None;
    let mut all_solid = true;
    for (mesh, matrices, surface) in world
        .query::<(&MeshId, &WorldMatrices, &Surface)>()
        .iter(world)
    {
        let (Ok(matrices), Some(data)) = (&matrices.0, meshes.get(mesh.0 as usize)) else {
            continue;
        };
        first_surface.get_or_insert_with(|| surface.clone());
        let solid = *solid_meshes
            .entry(mesh.0)
            .or_insert_with(|| data.is_solid());
        all_solid &= solid && !matrices.mirrored;
        append_in_world(&mut merged, data, matrices);
    }
    let surface = first_surface.ok_or_else(|| anyhow::anyhow!("the scene draws nothing"))?;
    Ok((merged, surface, all_solid))
}

fn buffer(device: &wgpu::Device, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents,
        usage,
    })
}

/// A group of buffers, one binding each, from their types and contents; and its layout.
fn buffer_group(
    device: &wgpu::Device,
    buffers: &[(wgpu::BufferBindingType, &[u8])],
) -> (wgpu::BindGroupLayout, wgpu::BindGroup) {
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
            buffer(device, contents, usage)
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
}

/// The engine's shader, specialised by `constants` for the scene's lights and shading, over the
/// globals and objects groups, drawing untextured into `format`; with `front_only`, back faces
/// left out.
fn pipeline(
    device: &wgpu::Device,
    [globals, objects]: [&wgpu::BindGroupLayout; 2],
    constants: &[(&str, f64)],
    format: TargetFormat,
    front_only: bool,
) -> wgpu::RenderPipeline {
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("one-draw phong.wgsl"),
        source: wgpu::ShaderSource::Wgsl(crate::render::phong::shader_source().into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(globals), Some(objects)],
        immediate_size: 0,
    });
    let vertex_attributes =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
    let instance_attributes = InstanceRaw::attributes(3);
    let specialised = wgpu::PipelineCompilationOptions {
        constants,
        ..Default::default()
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("one draw"),
        layout: Some(&pipeline_layout),
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs_main"),
            compilation_options: specialised.clone(),
            buffers: &[
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &vertex_attributes,
                }),
                Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<InstanceRaw>() as u64,
                    step_mode: wgpu::VertexStepMode::Instance,
                    attributes: &instance_attributes,
                }),
            ],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: front_only.then_some(wgpu::Face::Back),
            ..Default::default()
        },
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
            compilation_options: specialised,
            targets: &[Some(format.color.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Appends `mesh` as `matrices` place it: positions in world space (rounded to f32 here, where
/// the engine's shader takes them relative to the eye), normals through the normal matrix.
fn append_in_world(merged: &mut MeshData, mesh: &MeshData, matrices: &DrawMatrices) {
    let first = merged.vertices.len() as u32;
    let normal_matrix = matrices.linear_f64().inverse().transpose();
    merged.vertices.extend(mesh.vertices.iter().map(|v| {
        let position = matrices.linear.as_dmat3() * glam::Vec3::from(v.position).as_dvec3()
            + matrices.translation;
        Vertex {
            position: position.as_vec3().to_array(),
            normal: (normal_matrix * glam::Vec3::from(v.normal).as_dvec3())
                .as_vec3()
                .to_array(),
            uv: v.uv,
        }
    }));
    merged
        .indices
        .extend(mesh.indices.iter().map(|index| first + index));
}
