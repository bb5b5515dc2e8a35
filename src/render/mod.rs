//! Rendering: device setup, the Phong pass, offscreen targets and readback.
//!
//! Reads components and resources of the World and owns every wgpu object. It never opens a
//! file: what it draws arrives through `ecs`.

pub mod gpu;
pub mod gpu_types;
pub mod offscreen;
pub mod phong;

use bevy_ecs::prelude::*;
use image::RgbaImage;

use crate::assets::LoadedScene;
use crate::ecs::{self, Propagate};
pub use gpu::Gpu;
pub use offscreen::{Attachments, FrameViews, OffscreenTarget, read_texture};
pub use phong::{Lighting, PhongRenderer, TargetFormat, UploadStats};

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found: {0} (on a machine without a GPU, install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)"
    )]
    NoAdapter(String),
    #[error("the graphics device failed: {0}")]
    Device(String),
    #[error("{0}")]
    Settings(String),
}

/// Size and antialiasing of a render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel: 1 or 4, the counts every adapter supports.
    pub msaa: u32,
    pub lighting: Lighting,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self::sized(800, 600, 4)
    }
}

impl RenderSettings {
    /// Per-fragment lighting at the given size and sample count.
    pub fn sized(width: u32, height: u32, msaa: u32) -> Self {
        Self {
            width,
            height,
            msaa,
            lighting: Lighting::PerFragment,
        }
    }

    pub fn validate(&self) -> Result<(), RenderError> {
        if ![1, 4].contains(&self.msaa) {
            return Err(RenderError::Settings(format!(
                "--msaa {} is not supported: use 1 or 4",
                self.msaa
            )));
        }
        if self.width == 0 || self.height == 0 || self.width > 16384 || self.height > 16384 {
            return Err(RenderError::Settings(format!(
                "{}x{} is not a usable size: width and height must be 1..=16384",
                self.width, self.height
            )));
        }
        Ok(())
    }
}

/// Adds the upload systems after the scene's own, so they see this frame's changes.
pub fn add_systems(schedule: &mut Schedule) {
    schedule.add_systems(
        (
            phong::upload_meshes,
            phong::upload_textures,
            phong::upload_objects,
        )
            .chain()
            .after(Propagate),
    );
}

/// A World holding a scene, ready to draw: the entities, the renderer resource and the frame
/// schedule.
pub struct SceneRenderer {
    pub gpu: Gpu,
    pub world: World,
    pub schedule: Schedule,
    target: OffscreenTarget,
    /// Made on the first timed frame where the adapter has timestamps, then reused.
    timer: Option<GpuTimer>,
}

impl SceneRenderer {
    pub fn new(
        gpu: Gpu,
        scene: &LoadedScene,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        let mut world = World::new();
        ecs::spawn::sync_scene(&mut world, scene);
        Self::with_world(gpu, world, settings)
    }

    /// Draws a World that already holds a scene (one kept current by hot reload, say).
    pub fn with_world(
        gpu: Gpu,
        world: World,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        settings.validate()?;
        let format = TargetFormat::for_mode(Self::color_mode(&world), settings.msaa);
        Self::build(gpu, world, settings, format)
    }

    /// Draws into a 32-bit float target with no clamping, so every NaN, infinity or value past
    /// 1 a frame computes can be read back: what the stability suite inspects.
    pub fn probing(
        gpu: Gpu,
        scene: &LoadedScene,
        width: u32,
        height: u32,
    ) -> Result<Self, RenderError> {
        let settings = RenderSettings::sized(width, height, 1);
        settings.validate()?;
        let mut world = World::new();
        ecs::spawn::sync_scene(&mut world, scene);
        let color = wgpu::TextureFormat::Rgba32Float;
        let usages = gpu
            .adapter
            .get_texture_format_features(color)
            .allowed_usages;
        if !usages.contains(wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC)
        {
            return Err(RenderError::Settings(format!(
                "{} cannot render into 32-bit float targets, which the stability suite reads; use Vulkan (lavapipe: apt-get install mesa-vulkan-drivers)",
                gpu.describe()
            )));
        }
        Self::build(
            gpu,
            world,
            settings,
            TargetFormat {
                color,
                sample_count: 1,
            },
        )
    }

    fn color_mode(world: &World) -> crate::scene::ColorMode {
        world
            .get_resource::<crate::ecs::components::SceneLook>()
            .map_or_else(Default::default, |look| look.color)
    }

    fn build(
        gpu: Gpu,
        mut world: World,
        settings: RenderSettings,
        format: TargetFormat,
    ) -> Result<Self, RenderError> {
        let largest = gpu.device.limits().max_texture_dimension_2d;
        if settings.width > largest || settings.height > largest {
            return Err(RenderError::Settings(format!(
                "{}x{} is larger than {} can render: at most {largest} a side",
                settings.width,
                settings.height,
                gpu.describe()
            )));
        }
        let color_mode = Self::color_mode(&world);
        world.insert_resource(
            PhongRenderer::new(&gpu.device, &gpu.queue, format, color_mode)
                .with_lighting(settings.lighting),
        );
        let mut schedule = ecs::frame_schedule();
        add_systems(&mut schedule);
        let target = OffscreenTarget::new(&gpu.device, format, (settings.width, settings.height));
        Ok(Self {
            gpu,
            world,
            schedule,
            target,
            timer: None,
        })
    }

    /// Sets the scene time the next frame shows.
    pub fn set_time(&mut self, seconds: f64) {
        self.world
            .resource_mut::<crate::ecs::components::SceneClock>()
            .seconds = seconds;
    }

    /// Runs one frame of systems and records its draw, with timestamps around the pass when
    /// `timer` is given.
    fn record_frame(&mut self, timer: Option<&GpuTimer>) -> wgpu::CommandEncoder {
        self.schedule.run(&mut self.world);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let views = FrameViews {
            timestamps: timer.map(|t| &t.queries),
            ..self.target.views()
        };
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, views);
            });
        if let Some(timer) = timer {
            timer.resolve(&mut encoder);
        }
        encoder
    }

    /// Draws one frame and waits until the GPU is done, reading no pixels back: what the
    /// report times. The GPU time comes from timestamp queries where the adapter has them.
    pub fn draw_and_wait(&mut self) -> Result<FrameTiming, RenderError> {
        if self.timer.is_none() && self.gpu.has_timestamps() {
            self.timer = Some(GpuTimer::new(&self.gpu));
        }
        // Out of `self` while the frame borrows it, and back after.
        let timer = self.timer.take();
        let started = std::time::Instant::now();
        let encoder = self.record_frame(timer.as_ref());
        self.gpu.queue.submit([encoder.finish()]);
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Device(e.to_string()))?;
        let wall = started.elapsed();
        let gpu = timer.as_ref().map(|t| t.read(&self.gpu)).transpose()?;
        self.timer = timer;
        Ok(FrameTiming { wall, gpu })
    }

    /// Draws one frame and returns its pixels.
    pub fn render(&mut self) -> Result<RgbaImage, RenderError> {
        let encoder = self.record_frame(None);
        self.target
            .read_back(&self.gpu.device, &self.gpu.queue, encoder)
    }

    /// Draws one frame of a [`Self::probing`] renderer and returns its unclamped pixels.
    pub fn render_float(&mut self) -> Result<Vec<[f32; 4]>, RenderError> {
        let encoder = self.record_frame(None);
        self.target
            .read_back_float(&self.gpu.device, &self.gpu.queue, encoder)
    }
}

/// How long one frame took: wall time of systems + record + submit + wait, and the pass's own
/// GPU time where the adapter has timestamp queries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTiming {
    pub wall: std::time::Duration,
    pub gpu: Option<std::time::Duration>,
}

/// Two timestamps around the Phong pass, resolved into a buffer the CPU can read.
struct GpuTimer {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    readable: wgpu::Buffer,
}

impl GpuTimer {
    fn new(gpu: &Gpu) -> Self {
        let buffer = |label, usage| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Self {
            queries: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolved: buffer(
                "timestamps",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            readable: buffer(
                "timestamps (readable)",
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            ),
        }
    }

    fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.queries, 0..2, &self.resolved, 0);
        encoder.copy_buffer_to_buffer(&self.resolved, 0, &self.readable, 0, 16);
    }

    fn read(&self, gpu: &Gpu) -> Result<std::time::Duration, RenderError> {
        let slice = self.readable.slice(..);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Device(e.to_string()))?;
        let ticks: [u64; 2] = {
            let mapped = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Device(e.to_string()))?;
            bytemuck::pod_read_unaligned(&mapped[..16])
        };
        self.readable.unmap();
        let nanos =
            ticks[1].saturating_sub(ticks[0]) as f64 * f64::from(gpu.queue.get_timestamp_period());
        Ok(std::time::Duration::from_nanos(nanos as u64))
    }
}

/// Renders a loaded scene once, at scene time zero, on a fresh headless device.
pub fn render_scene(
    scene: &LoadedScene,
    settings: RenderSettings,
) -> Result<RgbaImage, RenderError> {
    render_scene_at(scene, settings, 0.0)
}

/// Renders a loaded scene once, at `seconds` of scene time, on a fresh headless device.
pub fn render_scene_at(
    scene: &LoadedScene,
    settings: RenderSettings,
    seconds: f64,
) -> Result<RgbaImage, RenderError> {
    let mut renderer = SceneRenderer::new(Gpu::headless()?, scene, settings)?;
    renderer.set_time(seconds);
    renderer.render()
}
