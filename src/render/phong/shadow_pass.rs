//! The shadow pass, each frame: shadow maps and their pipelines made or let go as the lights
//! ask, each shadow-casting light's views fitted to the scene, and every caster's depth drawn
//! into those of the light's layers that what changed reaches, before the main pass reads them.
//! What the maps are and how a light's views are worked out is `shadows`'; this records
//! nothing of the main pass.

use bevy_ecs::prelude::*;
use glam::{DVec3, Mat4};

use super::arena::MeshArena;
use super::cascades::{CameraView, CascadeFit};
use super::culling::{Frustum, seen_runs, sights};
use super::draw_list::{BatchKey, DrawList};
use super::draws::{DrawCalls, Elements};
use super::instances::{InstanceRecords, Sent};
use super::pipelines::{Sides, Variant};
use super::shadows::LayerSource;
use super::slots::ObjectSlots;
use super::{PhongRenderer, shadows};
use crate::ecs::components::Light;
use crate::render::Gpu;
use crate::render::gpu_types::ShadowSlot;

impl PhongRenderer {
    /// Shadow maps and pipelines exist exactly while some light casts shadows (`layers` of
    /// them in all, `size` texels a side).
    /// A device that refuses the shadow pipeline or maps leaves the scene drawn without
    /// shadows (said once), rather than dark or broken.
    pub(super) fn prepare_shadows(&mut self, (layers, size): (u32, u32)) {
        let wanted = layers > 0 && !self.shadows_refused;
        if let Some(refused) = self.pipelines.set_shadowed(&self.gpu, wanted) {
            self.refuse_shadows(refused);
            return;
        }
        let fits = self
            .shadow_maps
            .as_ref()
            .is_some_and(|maps| maps.layer_count() == layers && maps.size == size);
        if !wanted {
            self.shadow_maps = None;
        } else if !fits && let Some(pipelines) = self.pipelines.shadows() {
            let made = self.gpu.scoped(|| {
                shadows::ShadowMaps::new(
                    &self.gpu.device,
                    self.gpu.adapter.get_info().backend,
                    (layers, size),
                    &pipelines.main_layout,
                    &pipelines.pass_layout,
                )
            });
            match made {
                Ok(maps) => self.shadow_maps = Some(maps),
                Err(e) => self.refuse_shadows(format!("the shadow maps: {e}")),
            }
        }
        // What moved is what tells a layer to be drawn again; without maps, nothing to track.
        self.objects.tracks_moves = self.shadow_maps.is_some();
    }

    fn refuse_shadows(&mut self, why: String) {
        self.problems
            .push(format!("{why}; the scene is drawn without shadows"));
        self.shadows_refused = true;
        self.shadow_maps = None;
        self.pipelines.set_shadowed(&self.gpu, false);
    }

    /// Fits each shadow-casting light's views to the scene (a directional light's to `view`
    /// too) and draws the casters' depth into its layers (`first_layers`, by light): those not
    /// drawn yet, those whose source changed (a cascade's fit among it), and those that see a
    /// caster that moved this frame. Each layer draws only the casters whose bounding sphere
    /// reaches into its view: a point light's face, those on its side; a cascade, those over
    /// its slice.
    pub(super) fn draw_shadows(
        &mut self,
        world: &mut World,
        encoder: &mut wgpu::CommandEncoder,
        view: CameraView,
        lights: &[(Light, DVec3)],
        first_layers: &[Option<ShadowSlot>],
    ) {
        let camera = view.camera;
        if self.shadow_maps.is_none() {
            return;
        }
        let Some(bounds) = self.scene_bounds(world) else {
            return;
        };
        let (Some(maps), Some(pipelines)) = (&mut self.shadow_maps, self.pipelines.shadows())
        else {
            return;
        };
        let Ok(depth) = &pipelines.depth else {
            return;
        };
        let casters = (self.stats.draw_lists, self.meshes.generation);
        let (matrices, sources) = layer_views(
            lights,
            first_layers,
            view,
            (bounds, casters),
            (&maps.drawn_from, maps.size),
        );
        self.gpu
            .queue
            .write_buffer(&maps.matrices, 0, bytemuck::cast_slice(&matrices));
        self.shadow_casters
            .resize_with(maps.drawn_from.len(), Default::default);
        for (layer, source) in sources.into_iter().enumerate() {
            let Some(source) = source else {
                continue;
            };
            let frustum = Frustum::new(Mat4::from_cols_array_2d(&matrices[layer]));
            let moved_in_view = self
                .objects
                .moved
                .iter()
                .any(|&sphere| frustum.holds_around(camera.eye, sphere));
            if maps.drawn_from[layer] == Some(source) && !moved_in_view {
                continue;
            }
            let in_view = &mut self.shadow_casters[layer];
            let sent = in_view.gather(
                &self.gpu,
                self.multi_draw,
                (&frustum, camera.eye),
                &self.draw_list,
                &self.objects,
                &self.meshes,
            );
            self.stats.buffers += sent.buffers;
            self.stats.object_writes += sent.writes;
            self.shadow_layers_drawn += 1;
            self.shadow_casters_drawn += in_view.count as u64;
            // Cleared whatever it holds: a layer none of whose casters is in view is empty.
            let mut pass = begin_layer_pass(encoder, &maps.layer_views[layer]);
            if let Some(instances) = &in_view.instances.buffer
                && in_view.count > 0
                && in_view.draws.bind(&mut pass, &self.meshes, instances)
            {
                pass.set_pipeline(if source.fit.is_some() {
                    &depth.cascades
                } else {
                    &depth.perspective
                });
                pass.set_bind_group(0, &self.globals_bind_group, &[]);
                pass.set_bind_group(1, &self.objects.bind_group, &[]);
                pass.set_bind_group(3, &maps.pass_group, &[maps.layer_offset(layer as u32)]);
                for group in &in_view.draws.groups {
                    in_view.draws.record(&mut pass, group, instances);
                }
            }
            drop(pass);
            maps.drawn_from[layer] = Some(source);
        }
    }
}

/// One shadow layer's casters: those whose bounding sphere reaches into its view, in draw-list
/// order, with their draw calls; worked out each time the layer is drawn.
#[derive(Default)]
pub(super) struct LayerCasters {
    instances: InstanceRecords,
    draws: DrawCalls,
    count: usize,
    /// Counts the times the list was worked out, for its draws.
    version: u64,
}

impl LayerCasters {
    /// Works out which casters of the draw list reach into `view` (an eye-relative frustum and
    /// the eye), and writes their records whole and their draws.
    fn gather(
        &mut self,
        gpu: &Gpu,
        multi_draw: bool,
        (frustum, eye): (&Frustum, DVec3),
        draw_list: &DrawList,
        objects: &ObjectSlots,
        meshes: &MeshArena,
    ) -> Sent {
        // A layer draws both sides of every caster: how near its light is does not matter.
        let seen = sights(&draw_list.slots, &|slot| {
            frustum.sight(eye, objects.sphere(slot), 0.0)
        });
        let casters = draw_list.batches.iter().filter(|b| b.key.casts_shadows);
        let (order, runs) = seen_runs(casters.clone(), &draw_list.slots, &seen);
        // One group for every caster: the depth pass binds no maps.
        let runs = casters.zip(runs).map(|(batch, run)| {
            let key = BatchKey {
                variant: Variant::Untextured,
                maps: None,
                ..batch.key
            };
            (key, Sides::Both, run.instances)
        });
        self.count = order.len();
        self.version += 1;
        // Written whole: while the layer was kept, records it holds may have changed (with
        // shadows off, say, when no move is tracked).
        let sent = self
            .instances
            .write_whole(gpu, "shadow casters", order, objects.records());
        let made = self.draws.rebuild(
            gpu,
            multi_draw,
            (runs, std::iter::empty()),
            meshes,
            Elements::Triangles,
            (self.version, meshes.generation),
        );
        Sent {
            buffers: sent.buffers + made,
            ..sent
        }
    }
}

/// Every layer's light matrix, as the maps' matrix buffer holds them (the identity in layers no
/// light uses), and what each is drawn from (`None` for a layer no light uses): each
/// shadow-casting light's views at its first layer on, a cascade kept at the fit it was last
/// drawn with (`drawn_from`) while that serves.
fn layer_views(
    lights: &[(Light, DVec3)],
    first_layers: &[Option<ShadowSlot>],
    view: CameraView,
    (bounds, casters): ((DVec3, DVec3), (u64, u64)),
    (drawn_from, map_size): (&[Option<LayerSource>], u32),
) -> (Vec<[[f32; 4]; 4]>, Vec<Option<LayerSource>>) {
    let mut matrices = vec![Mat4::IDENTITY.to_cols_array_2d(); shadows::MAX_SHADOW_LAYERS];
    let mut sources = vec![None; drawn_from.len()];
    for ((light, at), slot) in lights.iter().zip(first_layers) {
        let Some(slot) = slot else { continue };
        let first = slot.first_layer as usize;
        let layers = first..first + slot.layout.layers() as usize;
        let previous: Vec<Option<CascadeFit>> = drawn_from[layers]
            .iter()
            .map(|source| source.and_then(|s| s.fit))
            .collect();
        let views = shadows::light_views(light, *at, view, bounds, (&previous, map_size));
        for (k, (matrix, fit)) in views.into_iter().enumerate() {
            matrices[first + k] = matrix.to_cols_array_2d();
            sources[first + k] = Some(LayerSource {
                kind: light.kind,
                at: *at,
                bounds,
                casters,
                fit,
            });
        }
    }
    (matrices, sources)
}

/// A depth-only pass into one layer of the maps, cleared to the far plane.
fn begin_layer_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    layer: &wgpu::TextureView,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("shadow pass"),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: layer,
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
