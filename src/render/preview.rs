//! A frame drawn at a fraction of its size and scaled up to it: what the viewer shows while the
//! camera moves on a device too slow for full-resolution frames (a software adapter), so a drag
//! answers at once; the frame after the camera stops is drawn whole again.
//!
//! Owns the small target and the pass that scales it up (one triangle over the output, sampled
//! with linear filtering), both made the first time a preview is drawn.

use std::time::Instant;

use bevy_ecs::prelude::*;

use super::target::{Attachments, TargetFormat, texture};
use super::{Gpu, PhongRenderer};

const SHADER: &str = include_str!("../../shaders/upscale.wgsl");

/// How long a frame may take while the camera moves, in seconds: slower than this, the viewer
/// draws moving frames small, so a drag answers at about 20 frames a second.
pub const MOVING_FRAME_BUDGET: f64 = 0.05;

/// The largest fraction a side is divided by.
pub const MAX_DIVISOR: u32 = 4;

/// How small moving frames are drawn: the divisor steps up while moving frames, timed from one
/// present to the next, take longer than the budget ([`MOVING_FRAME_BUDGET`] by default), and
/// down while they
/// take under half of it (a frame's cost is not all in its pixels, so it is found by trying,
/// not worked out). Whether the last frame was a preview, so a whole one follows once the
/// camera stops.
#[derive(Debug)]
pub struct Pacing {
    /// Seconds a moving frame may take; 0: moving frames are always whole.
    budget: f64,
    last_present: Option<Instant>,
    divisor: u32,
    /// The last frame shown was drawn small.
    pub previewed: bool,
}

impl Default for Pacing {
    fn default() -> Self {
        Self::with_budget(MOVING_FRAME_BUDGET)
    }
}

impl Pacing {
    /// Pacing against `budget` seconds a moving frame; 0 keeps every frame whole.
    pub fn with_budget(budget: f64) -> Self {
        Self {
            budget,
            last_present: None,
            divisor: 1,
            previewed: false,
        }
    }

    /// How many times smaller a moving frame is drawn now.
    pub fn divisor(&self) -> u32 {
        self.divisor
    }

    /// A frame drawn `divisor` times smaller was presented at `now`; `moving` while the camera
    /// moved.
    pub fn presented(&mut self, divisor: u32, moving: bool, now: Instant) {
        // Frames drawn back to back time each other; after a pause the gap says nothing.
        if let Some(last) = self.last_present.filter(|_| moving) {
            let took = now.duration_since(last).as_secs_f64();
            if self.budget == 0.0 {
                self.divisor = 1;
            } else if took > self.budget && took < 1.0 {
                self.divisor = (divisor + 1).min(MAX_DIVISOR);
            } else if took < self.budget / 2.0 {
                self.divisor = divisor.saturating_sub(1).max(1);
            }
        }
        self.last_present = Some(now);
        self.previewed = divisor > 1;
    }
}

/// The small target of one size and format, and what scales it up.
pub struct Preview {
    target: TargetFormat,
    size: (u32, u32),
    attachments: Attachments,
    colour: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
    bind_group: wgpu::BindGroup,
}

impl Preview {
    /// A preview of frames `size` in `target`, each side divided by `divisor`.
    pub fn new(gpu: &Gpu, target: TargetFormat, size: (u32, u32), divisor: u32) -> Self {
        let device = &gpu.device;
        let small = (
            size.0.div_ceil(divisor).max(1),
            size.1.div_ceil(divisor).max(1),
        );
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let colour = texture(device, "preview", target.color, 1, usage, small)
            .create_view(&Default::default());
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("upscale.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("preview"),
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
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("preview"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("preview"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&colour),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("preview"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("preview"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_cover"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: Default::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_upscale"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target.color,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Self {
            target,
            size,
            attachments: Attachments::new(device, target, small),
            colour,
            pipeline,
            bind_group,
        }
    }

    /// Whether this preview draws frames of `size` in `target`, divided by `divisor`.
    pub fn fits(&self, target: TargetFormat, size: (u32, u32), divisor: u32) -> bool {
        let small = (
            size.0.div_ceil(divisor).max(1),
            size.1.div_ceil(divisor).max(1),
        );
        self.target == target && self.size == size && self.attachments.size == small
    }

    /// Draws the frame small, then scales it up into `output` (a single-sample view of the
    /// size and format the preview was made for).
    pub fn draw(
        &self,
        renderer: &mut PhongRenderer,
        world: &mut World,
        encoder: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
    ) {
        renderer.draw(world, encoder, self.attachments.views(&self.colour));
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("preview upscale"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: output,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.draw(0..3, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn moving_frames_are_drawn_smaller_while_slow_and_whole_again_when_fast() {
        let mut pacing = Pacing::default();
        let start = Instant::now();
        let at = |ms: u64| start + Duration::from_millis(ms);
        // Still frames, however slow, change nothing.
        pacing.presented(1, false, at(0));
        pacing.presented(1, false, at(400));
        assert_eq!(pacing.divisor(), 1);
        // Moving frames of 150 ms: one step smaller each, up to the most.
        let mut now = 400;
        for expected in [2, 3, 4, 4] {
            now += 150;
            pacing.presented(pacing.divisor(), true, at(now));
            assert_eq!(pacing.divisor(), expected);
        }
        assert!(pacing.previewed);
        // Within the budget: kept. Well within: a step back.
        now += 40;
        pacing.presented(pacing.divisor(), true, at(now));
        assert_eq!(pacing.divisor(), 4);
        now += 10;
        pacing.presented(pacing.divisor(), true, at(now));
        assert_eq!(pacing.divisor(), 3);
        // A pause of seconds says nothing of a frame's cost.
        now += 5000;
        pacing.presented(pacing.divisor(), true, at(now));
        assert_eq!(pacing.divisor(), 3);
        // The frame after the camera stopped is whole.
        pacing.presented(1, false, at(now + 10));
        assert!(!pacing.previewed);
        // Without a budget every frame is whole, however slow.
        let mut whole = Pacing::with_budget(0.0);
        for k in 0..4 {
            whole.presented(whole.divisor(), true, at(1000 * k));
            whole.presented(whole.divisor(), true, at(1000 * k + 300));
        }
        assert_eq!(whole.divisor(), 1);
    }
}
