//! The Phong render pass: GPU copies of meshes, textures and entity records, kept current by
//! systems that upload only what changed (`uploads`), the pipelines (`pipelines`), and the
//! draw that reads them: where a light casts shadows, a shadow pass into its layers of the
//! shadow maps (`shadow_pass`, drawing into `shadows`), then the main pass.
//!
//! Each entity's record (matrices, material index) is kept on the CPU, a slot per entity,
//! written only where an entity changed; draws read records as instance-rate vertex
//! attributes from instance buffers (`instances`) holding them in draw order, and the
//! materials, which entities share by that index, from one storage buffer. Entities that
//! share pipeline, maps and mesh are drawn as one instanced draw: the draw list (`draw_list`,
//! one run of instances per batch) is built when entities join, leave or change mesh or maps,
//! and kept otherwise; the main pass draws only the instances of it the camera sees
//! (`culling`), the blended ones last, farthest first. Every mesh lies in one vertex and one
//! index buffer (`arena`), so the batches sharing pipeline and maps go to the device as one
//! multi-draw (`draws`) where it has them: a still frame makes no buffer and records a call per
//! pipeline and maps however many entities and meshes there are (else a call per batch in
//! view). The grid and edges (`aids`) are drawn over the scene only when asked.

mod aids;
mod arena;
mod bindings;
mod cascades;
mod culling;
mod draw_list;
mod draws;
mod instances;
#[cfg(test)]
mod layouts;
mod pipelines;
mod shadow_pass;
mod shadows;
mod slots;
mod streams;
mod uploads;

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};

use super::gpu_types::{GlobalsRaw, ShadowSlot};
use super::target::{FrameViews, TargetFormat};
use super::{Gpu, RenderError};
use crate::core::color::ColorMode;
use crate::core::lighting::Shading;
use crate::core::material::Maps;
use crate::core::mesh::box_under;
use crate::core::texture::TextureImage;
use crate::core::transform::Transform;
use crate::ecs::components::{
    Camera, Light, LightMarker, MeshId, SceneLook, ViewAids, WorldMatrices,
};
use arena::MeshArena;
use draw_list::DrawList;
use draws::{DrawCalls, Elements};
pub use pipelines::Lighting;
// The one-draw path of `phong bench frame` draws with the engine's own shader, specialised as
// the pass specialises it.
#[cfg(any(test, feature = "tools"))]
pub(crate) use pipelines::shader_source;
#[cfg(test)]
pub(crate) use pipelines::shadowed_shader_source;
use pipelines::{Coverage, Pipelines, Sides, Variant};
use slots::ObjectSlots;
use uploads::GpuImage;
pub use uploads::{UploadStats, upload_meshes, upload_objects, upload_textures};

/// The constants the pass's pipelines specialise its shader with, for `lights` and `shading`.
#[cfg(feature = "tools")]
pub(crate) fn shader_constants<'a>(
    lights: impl Iterator<Item = &'a Light>,
    shading: Shading,
) -> [(&'static str, f64); 4] {
    pipelines::LightFeatures::of(lights, shading).constants()
}

/// The bounds of every drawn part, which shadow maps and the grid are fitted to, and the counts
/// of slot writes, draw lists and mesh uploads they were taken at: taken again only when an
/// entity moved, came or went, or a mesh changed.
#[derive(Clone, Copy)]
struct SceneBounds {
    taken_at: (u64, u64, u64),
    bounds: Option<(DVec3, DVec3)>,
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
    draw_list: DrawList,
    /// What of the draw list the camera sees: what the main pass draws.
    visible: culling::Visible,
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
    /// Shadow layers drawn since the renderer was made: a layer is drawn again only when
    /// its light, the scene's bounds or a caster it sees changed.
    shadow_layers_drawn: u64,
    /// Caster instances drawn into those layers, each only into the layers it reaches into.
    shadow_casters_drawn: u64,
    scene_bounds: Option<SceneBounds>,
    /// The grid and edges, built when first asked for.
    aids: aids::Aids,
    /// The device refused shadows once: they are not tried again.
    shadows_refused: bool,
    anisotropic: bool,
    /// Every mesh of the scene, in one vertex and one index buffer.
    meshes: MeshArena,
    /// Multi-draws where the device has them (see [`DrawCalls`]).
    multi_draw: bool,
    /// The main pass's draw calls, from the visible instances.
    main_draws: DrawCalls,
    /// Each shadow layer's casters in view and their draw calls, by layer.
    shadow_casters: Vec<shadow_pass::LayerCasters>,
    /// Draw calls the last frame's main pass recorded.
    draw_calls: usize,
    stats: UploadStats,
    /// What the device refused since the last [`Self::take_problems`].
    problems: Vec<String>,
    /// Made since the last upload: the next one takes everything in the World, not just what
    /// changed (a resource's own added flag does not survive `World::resource_scope`).
    fresh: bool,
    /// The arena generation the slots' bounding spheres were made with: a reload that changes a
    /// mesh changes no entity, yet their spheres must follow the mesh.
    spheres_generation: u64,
    /// The colour mode changed, or a streamed image became whole: every surface's maps are made
    /// again on the next upload.
    maps_outdated: bool,
    /// Images being written over frames, their stand-ins drawn meanwhile.
    streams: Vec<streams::Stream>,
    /// How many bytes of them a frame writes.
    stream_share: u64,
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
        let set_up = |e| RenderError::Gpu(format!("the Phong pass cannot be set up: {e}"));
        let pipelines = Pipelines::new(gpu, target).map_err(set_up)?;
        let made = gpu.scoped(|| {
            let globals_buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("globals"),
                size: std::mem::size_of::<GlobalsRaw>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("globals"),
                layout: pipelines.globals_layout(),
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: globals_buffer.as_entire_binding(),
                }],
            });
            let objects = ObjectSlots::new(device, pipelines.material_layout());
            (globals_buffer, globals_bind_group, objects)
        });
        let (globals_buffer, globals_bind_group, objects) = made.map_err(set_up)?;
        Ok(Self {
            gpu: gpu.clone(),
            color_mode,
            pipelines,
            globals_buffer,
            globals_bind_group,
            objects,
            draw_list: DrawList {
                batches: Vec::new(),
                stale: true,
                slots: Vec::new(),
                one_sided: false,
            },
            visible: culling::Visible::default(),
            sampler: None,
            textures: Vec::new(),
            map_groups: HashMap::new(),
            blank: None,
            shadow_maps: None,
            shadow_layers_drawn: 0,
            shadow_casters_drawn: 0,
            scene_bounds: None,
            aids: aids::Aids::default(),
            shadows_refused: false,
            anisotropic: true,
            meshes: MeshArena::default(),
            multi_draw: gpu.has_multi_draw(),
            main_draws: DrawCalls::default(),
            shadow_casters: Vec::new(),
            draw_calls: 0,
            stats: UploadStats::default(),
            problems: Vec::new(),
            fresh: true,
            spheres_generation: 0,
            maps_outdated: false,
            streams: Vec::new(),
            stream_share: streams::BYTES_PER_FRAME,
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

    /// Draws into `target`, in `color_mode`, from the next frame. Meshes, entity slots and the
    /// pipelines built before stay (switching back builds nothing); only colour images are made
    /// again and vertex colours written again in a new colour mode, as it decides how they are
    /// stored (sRGB-decoded or not) and averaged into mip levels.
    pub fn set_target(&mut self, target: TargetFormat, color_mode: ColorMode) {
        self.pipelines.set_target(target);
        if color_mode != self.color_mode {
            self.color_mode = color_mode;
            for (_, image) in &mut self.textures {
                image.forget_colour_copy();
            }
            // A colour copy streamed in the old mode is of no use in the new one.
            self.streams
                .retain(|stream| stream.copy != GpuImage::copy_index(true));
            self.blank = None;
            self.map_groups.clear();
            self.maps_outdated = true;
        }
    }

    /// Chooses where lighting is evaluated; before the first draw, as pipelines are built then.
    pub fn with_lighting(mut self, lighting: Lighting) -> Self {
        self.pipelines.set_lighting(lighting);
        self
    }

    /// Chooses how many bytes of a replaced image a frame writes while its stand-in is drawn
    /// (32 MB unless told): a frame writes at least a row.
    pub fn set_stream_share(&mut self, bytes_per_frame: u64) {
        self.stream_share = bytes_per_frame;
    }

    /// Chooses whether textures are filtered anisotropically (the default); before the first
    /// textured upload, as the sampler is made then.
    pub fn with_anisotropy(mut self, anisotropic: bool) -> Self {
        self.anisotropic = anisotropic;
        self
    }

    /// How many pipelines this renderer took: one per variant the scene has drawn, in each
    /// lighting and target it has drawn with.
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.count()
    }

    /// How many pipelines the device has built for every renderer on it: a second renderer
    /// drawing what a first drew adds none.
    pub fn pipelines_built_on_device(&self) -> usize {
        self.pipelines.count_on_device()
    }

    /// Whether `entity` has a record slot: every drawn part has one, a part that cannot be
    /// drawn (a singular transform) never gets one.
    pub fn has_slot(&self, entity: Entity) -> bool {
        self.objects.slot_of.contains(entity)
    }

    /// How many instanced draws a frame makes: one per pipeline, maps and mesh that entities
    /// share.
    pub fn batch_count(&self) -> usize {
        self.draw_list.batches.len()
    }

    /// How many draw calls the last frame's main pass recorded: one multi-draw per pipeline and
    /// maps where the device has them, else one per batch the camera sees.
    pub fn draw_calls(&self) -> usize {
        self.draw_calls
    }

    /// Whether batches sharing pipeline and maps go to the device as one multi-draw.
    pub fn multi_draws(&self) -> bool {
        self.multi_draw
    }

    /// Chooses whether batches sharing pipeline and maps go to the device as one multi-draw
    /// (where it has them: the default) or as a draw call each; before the first draw.
    pub fn with_multi_draw(mut self, multi_draw: bool) -> Self {
        self.multi_draw = multi_draw && self.gpu.has_multi_draw();
        self
    }

    /// How many instances the last frame's main pass drew: those the camera sees.
    pub fn drawn_instances(&self) -> usize {
        self.visible.count
    }

    /// How many of them the last main pass drew front faces only: instances of solid meshes,
    /// every one of their batch seen from outside.
    pub fn front_only_instances(&self) -> usize {
        self.main_draws.instances_showing(Sides::Front)
    }

    /// How many distinct materials the material buffer holds (entities share them by index).
    pub fn material_count(&self) -> usize {
        self.objects.material_count()
    }

    pub fn upload_stats(&self) -> UploadStats {
        self.stats
    }

    /// Whether any texture has been uploaded or its bind group layout built.
    pub fn has_texture_resources(&self) -> bool {
        self.pipelines.has_texture_layout() || !self.map_groups.is_empty()
    }

    /// Whether a buffer of vertex colours was made (only for a scene with coloured meshes).
    pub fn has_color_resources(&self) -> bool {
        self.meshes
            .buffers
            .as_ref()
            .is_some_and(|buffers| buffers.colors.is_some())
    }

    /// Whether a buffer of tangents was made (only for a scene with normal-mapped parts).
    pub fn has_tangent_resources(&self) -> bool {
        self.meshes
            .buffers
            .as_ref()
            .is_some_and(|buffers| buffers.tangents.is_some())
    }

    /// Records the pass into `encoder`; `frame` must match the target the renderer was made for.
    /// The shadow pass comes first where a light casts shadows, then the main pass with the
    /// aids asked for.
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
        let look = world
            .get_resource::<SceneLook>()
            .copied()
            .unwrap_or_default();
        let (lights, shadow_layers) =
            self.prepare_lights(world, camera.as_ref(), size, look.shading);
        self.update_draw_list(world);
        if let Some(camera) = &camera {
            self.cull(camera, aspect);
        }
        self.prepare_batches();
        if let Some(camera) = &camera {
            let view = cascades::CameraView {
                camera,
                aspect: f64::from(aspect),
            };
            self.draw_shadows(world, encoder, view, &lights, &shadow_layers);
        }
        let asked = world
            .get_resource::<ViewAids>()
            .copied()
            .unwrap_or_default();
        self.prepare_aids(world, asked, camera.as_ref());
        self.draw_main(encoder, frame, look.background, camera.is_some(), asked);
        // Every instance buffer has taken the records written this frame, drawn or not, and
        // every shadow layer has been drawn again where they moved.
        self.objects.changed.clear();
        self.objects.moved.clear();
    }

    /// The scene's lights with their positions, and each one's shadow layers. The pipelines
    /// are specialised to them and shadow maps made to hold their layers; with a camera, the
    /// globals (camera and lights, for a frame of `size`) are written.
    fn prepare_lights(
        &mut self,
        world: &mut World,
        camera: Option<&Camera>,
        size: (u32, u32),
        shading: Shading,
    ) -> (Vec<(Light, DVec3)>, Vec<Option<ShadowSlot>>) {
        let lights: Vec<(Light, DVec3)> = world
            .query::<(&Light, &Transform)>()
            .iter(world)
            .map(|(light, transform)| (*light, transform.translation))
            .collect();
        let (shadow_layers, layer_count) = shadows::assign_layers(lights.iter().map(|(l, _)| l));
        self.pipelines
            .set_light_features(pipelines::LightFeatures::of(
                lights.iter().map(|(light, _)| light),
                shading,
            ));
        self.prepare_shadows((layer_count, shadows::map_size(&shadow_layers)));
        if let Some(camera) = camera {
            let globals = GlobalsRaw::new(
                camera,
                size,
                lights
                    .iter()
                    .zip(&shadow_layers)
                    .map(|((light, at), layer)| (light, *at, *layer)),
            );
            self.gpu
                .queue
                .write_buffer(&self.globals_buffer, 0, bytemuck::bytes_of(&globals));
        }
        (lights, shadow_layers)
    }

    /// What the draw list's batches bind: the pipeline of each variant in it (what the device
    /// refuses is reported), and maps for the coloured parts.
    fn prepare_batches(&mut self) {
        // A coloured part without maps binds blank ones, which no texture upload made.
        let colored: Vec<Maps<u32>> = self
            .draw_list
            .batches
            .iter()
            .filter(|b| b.key.variant == Variant::Colored)
            .filter_map(|b| b.key.maps)
            .collect();
        for maps in colored {
            self.prepare_maps(maps);
        }
        // Every batch's, in view or not, so one coming into view finds its pipeline built: for
        // each kind of element its mesh has.
        let mut wanted: Vec<(Variant, Sides, Coverage)> = Vec::new();
        for batch in &self.draw_list.batches {
            let Some(mesh) = self.meshes.get(batch.key.mesh) else {
                continue;
            };
            let sides: &[Sides] = if batch.key.coverage.blended {
                &[Sides::Back, Sides::Front]
            } else {
                &[self.draw_list.sides_from_outside(batch)]
            };
            let runs = draws::element_runs(batch.key.variant, mesh);
            for (variant, _) in runs.into_iter().filter(|(_, run)| run.count > 0) {
                for &sides in sides {
                    let (variant, sides, coverage, _) = draws::look(variant, sides, &batch.key);
                    wanted.push((variant, sides, coverage));
                }
            }
        }
        wanted.sort_unstable();
        wanted.dedup();
        for (variant, sides, coverage) in wanted {
            self.problems
                .extend(self.pipelines.prepare(&self.gpu, variant, sides, coverage));
        }
    }

    /// The main pass's draw calls, worked out again where the visible instances or the arena
    /// changed, and the pipeline each group draws with: a solid mesh's batch shows front faces
    /// only while every instance of it in view is seen from outside.
    fn prepare_main_draws(&mut self) {
        let made_for = (self.visible.version, self.meshes.generation);
        if !self.main_draws.is_current(made_for) {
            self.rebuild_main_draws(made_for);
        }
        // A solid batch seen from within draws both sides, which `prepare_batches` may not
        // have foreseen.
        for group in &self.main_draws.groups {
            let (variant, sides, coverage) = (group.variant, group.sides, group.coverage);
            self.problems
                .extend(self.pipelines.prepare(&self.gpu, variant, sides, coverage));
        }
    }

    fn rebuild_main_draws(&mut self, made_for: (u64, u64)) {
        let list = &self.draw_list;
        let draws = list
            .batches
            .iter()
            .zip(&self.visible.ranges)
            .map(|(batch, seen)| {
                let sides = if seen.from_outside {
                    list.sides_from_outside(batch)
                } else {
                    Sides::Both
                };
                (batch.key, sides, seen.instances.clone())
            });
        // Each blended instance's far side, then its near side.
        let blended = self.visible.back_to_front.iter().flat_map(|instance| {
            let key = list.batches[instance.batch].key;
            let sides = if instance.mirrors {
                [Sides::Front, Sides::Back]
            } else {
                [Sides::Back, Sides::Front]
            };
            let place = instance.place;
            sides.map(|sides| (key, sides, place..place + 1))
        });
        self.stats.buffers += self.main_draws.rebuild(
            &self.gpu,
            self.multi_draw,
            (draws, blended),
            &self.meshes,
            Elements::All,
            made_for,
        );
    }

    /// The main pass: `background`, then (with a camera) every visible batch with its pipeline
    /// and maps, then the edges and grid where `asked`.
    fn draw_main(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        frame: FrameViews<'_>,
        background: Vec3,
        has_camera: bool,
        asked: ViewAids,
    ) {
        if has_camera {
            self.prepare_main_draws();
        }
        let mut pass = begin_main_pass(encoder, frame, background);
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        if let Some(maps) = &self.shadow_maps {
            pass.set_bind_group(3, &maps.main_group, &[]);
        }
        self.draw_calls = 0;
        let (Some(instances), true) = (&self.visible.instances.buffer, has_camera) else {
            return;
        };
        if !self.main_draws.bind(&mut pass, &self.meshes, instances) {
            return;
        }
        pass.set_bind_group(1, &self.objects.bind_group, &[]);
        let mut bound: Option<(Variant, Sides, Coverage)> = None;
        for group in &self.main_draws.groups {
            let look = (group.variant, group.sides, group.coverage);
            // What the device refused is left out (and was reported when it was refused).
            let Some(pipeline) = self.pipelines.get(look.0, look.1, look.2) else {
                continue;
            };
            if let Some(maps) = &group.maps {
                match self.map_groups.get(maps).and_then(Option::as_ref) {
                    Some(bind_group) => pass.set_bind_group(2, bind_group, &[]),
                    None => continue,
                }
            }
            if bound != Some(look) {
                pass.set_pipeline(pipeline);
                bound = Some(look);
            }
            self.draw_calls += self.main_draws.record(&mut pass, group, instances);
        }
        if let Some(edges) = self.aids.edges().filter(|_| asked.edges) {
            pass.set_pipeline(edges);
            for group in (self.main_draws.groups.iter()).filter(|g| g.variant.draws_triangles()) {
                self.main_draws.record(&mut pass, group, instances);
            }
        }
        if asked.grid {
            self.aids.draw_grid(&mut pass);
        }
    }

    /// Builds what the aids asked for need, and this frame's grid.
    fn prepare_aids(&mut self, world: &mut World, asked: ViewAids, camera: Option<&Camera>) {
        let wanted = (asked.edges, asked.grid);
        if wanted == (false, false) {
            return;
        }
        let target = self.pipelines.target();
        let refused = self
            .aids
            .prepare(&self.gpu, &self.pipelines, target, wanted);
        self.problems.extend(refused);
        if let (true, Some(camera)) = (asked.grid, camera) {
            let lines = self
                .scene_bounds(world)
                .map(|bounds| aids::grid_lines(bounds, camera.up.as_dvec3(), camera.eye))
                .unwrap_or_default();
            self.aids.write_grid(&self.gpu, &lines);
        }
    }

    /// How many pipelines the grid and edges hold: none until asked for.
    pub fn aid_pipeline_count(&self) -> usize {
        self.aids.pipeline_count()
    }

    /// The bounds of every drawn part but the light markers, taken again only when an entity
    /// moved, came or went, or a mesh changed.
    fn scene_bounds(&mut self, world: &mut World) -> Option<(DVec3, DVec3)> {
        let taken_at = (
            self.stats.object_slots,
            self.stats.draw_lists,
            self.stats.meshes,
        );
        if let Some(kept) = self.scene_bounds
            && kept.taken_at == taken_at
        {
            return kept.bounds;
        }
        let bounds = world
            .query_filtered::<(&MeshId, &WorldMatrices), Without<LightMarker>>()
            .iter(world)
            .filter_map(|(mesh, matrices)| {
                let model = matrices.0.as_ref().ok()?.model();
                let (lo, hi) = self.meshes.get(mesh.0)?.bounds?;
                Some(box_under(lo, hi, model))
            })
            .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)));
        self.scene_bounds = Some(SceneBounds { taken_at, bounds });
        bounds
    }

    /// Whether shadow maps exist: only while some light casts shadows.
    pub fn has_shadow_resources(&self) -> bool {
        self.shadow_maps.is_some() || self.pipelines.shadows().is_some()
    }

    /// Shadow layers drawn since the renderer was made.
    pub fn shadow_layers_drawn(&self) -> u64 {
        self.shadow_layers_drawn
    }

    /// Caster instances drawn into shadow layers since the renderer was made.
    pub fn shadow_casters_drawn(&self) -> u64 {
        self.shadow_casters_drawn
    }
}

/// The main pass into `frame`: colour cleared to `background`, depth to the far plane (0, as
/// depth is reversed), timestamps written where the frame asks for them.
fn begin_main_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    frame: FrameViews<'_>,
    background: Vec3,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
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
    })
}
