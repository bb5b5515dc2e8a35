//! A World holding a scene with the renderer and the frame schedule beside it: what `phong
//! render`, the report and the tests draw with, headless.

use bevy_ecs::prelude::*;
use image::RgbaImage;

use super::preview::Preview;
use super::timer::GpuTimer;
use super::{
    FrameViews, Gpu, OffscreenTarget, PhongRenderer, RenderError, RenderSettings, TargetFormat,
    add_systems,
};
use crate::assets::LoadedScene;
use crate::core::color::ColorMode;
use crate::ecs::{
    self,
    components::{SceneClock, SceneLook, ViewAids},
};

/// A World holding a scene, ready to draw: the entities, the renderer resource and the frame
/// schedule.
pub struct SceneRenderer {
    pub gpu: Gpu,
    pub world: World,
    pub schedule: Schedule,
    target: OffscreenTarget,
    format: TargetFormat,
    /// The target's format follows the scene's colour mode (all but a probing renderer's).
    follows_color_mode: bool,
    /// Made on the first timed frame where the adapter has timestamps, then reused.
    timer: Option<GpuTimer>,
    /// Made on the first frame drawn small.
    preview: Option<Preview>,
}

impl SceneRenderer {
    pub fn new(
        gpu: Gpu,
        scene: &LoadedScene,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        Self::with_world(gpu, ecs::scene_world(scene), settings)
    }

    /// Draws `scene` with the view `aids`, taking the loaded scene so it is gone before the GPU
    /// work starts: the World holds all the frames need, and the loaded scene would otherwise
    /// come on top of both (a million objects: 2.7 GB at the peak, under 2 GB without it).
    pub fn owning(
        gpu: Gpu,
        mut scene: LoadedScene,
        aids: ViewAids,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        // What reading the scene left behind goes before the World is filled, and the scene
        // itself before the GPU is asked for anything. The World is made from the loaded
        // objects, so their descriptions as the file wrote them go first (a million: 0.4 GB).
        drop(std::mem::take(&mut scene.desc.objects));
        release_freed_memory();
        let mut world = ecs::scene_world(&scene);
        world.insert_resource(aids);
        drop(scene);
        release_freed_memory();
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
        let mut renderer = Self::build(gpu, world, settings, format)?;
        renderer.follows_color_mode = true;
        Ok(renderer)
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
        let world = ecs::scene_world(scene);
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

    fn color_mode(world: &World) -> ColorMode {
        world
            .get_resource::<SceneLook>()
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
            PhongRenderer::new(&gpu, format, color_mode)?
                .with_lighting(settings.lighting)
                .with_anisotropy(settings.anisotropic)
                .with_multi_draw(settings.multi_draw),
        );
        let mut schedule = ecs::frame_schedule();
        add_systems(&mut schedule);
        let target = OffscreenTarget::new(&gpu.device, format, (settings.width, settings.height));
        Ok(Self {
            gpu,
            world,
            schedule,
            target,
            format,
            follows_color_mode: false,
            timer: None,
            preview: None,
        })
    }

    /// After a reload that changed the scene's colour mode, draws into a target of its format;
    /// the Phong pass keeps its meshes, slots and pipelines.
    fn follow_color_mode(&mut self) {
        let mode = Self::color_mode(&self.world);
        let format = TargetFormat::for_mode(mode, self.format.sample_count);
        if !self.follows_color_mode || format == self.format {
            return;
        }
        self.format = format;
        self.target = OffscreenTarget::new(&self.gpu.device, format, self.target.attachments.size);
        self.world
            .resource_mut::<PhongRenderer>()
            .set_target(format, mode);
    }

    /// What the frames are drawn into: the format and the samples per pixel.
    pub fn target_format(&self) -> TargetFormat {
        self.format
    }

    /// The frames' size in pixels.
    pub fn size(&self) -> (u32, u32) {
        self.target.attachments.size
    }

    /// Sets the scene time the next frame shows.
    pub fn set_time(&mut self, seconds: f64) {
        self.world.resource_mut::<SceneClock>().seconds = seconds;
    }

    /// Runs one frame of systems and records its draw, with timestamps around the pass when
    /// `timer` is given, or, with `divisor` above 1, drawn that many times smaller and scaled
    /// up ([`Preview`]).
    fn record_frame(&mut self, timer: Option<&GpuTimer>, divisor: u32) -> wgpu::CommandEncoder {
        self.follow_color_mode();
        self.schedule.run(&mut self.world);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let views = FrameViews {
            timestamps: timer.map(|t| &t.queries),
            ..self.target.views()
        };
        if divisor > 1 {
            let size = self.size();
            if !self
                .preview
                .as_ref()
                .is_some_and(|p| p.fits(self.format, size, divisor))
            {
                self.preview = Some(Preview::new(&self.gpu, self.format, size, divisor));
            }
            let preview = self.preview.as_ref().expect("made above");
            let output = views.resolve.unwrap_or(views.color);
            self.world
                .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                    preview.draw(&mut renderer, world, &mut encoder, output);
                });
            return encoder;
        }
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
        self.timed_frame(1)
    }

    /// Like [`Self::draw_and_wait`], the frame drawn `divisor` times smaller and scaled up, as
    /// the viewer draws while the camera moves; no GPU time.
    pub fn preview_and_wait(&mut self, divisor: u32) -> Result<FrameTiming, RenderError> {
        self.timed_frame(divisor)
    }

    fn timed_frame(&mut self, divisor: u32) -> Result<FrameTiming, RenderError> {
        if self.timer.is_none() && self.gpu.has_timestamps() && divisor == 1 {
            self.timer = Some(GpuTimer::new(&self.gpu));
        }
        // Out of `self` while the frame borrows it, and back after.
        let timer = if divisor == 1 {
            self.timer.take()
        } else {
            None
        };
        let started = std::time::Instant::now();
        let encoder = self.record_frame(timer.as_ref(), divisor);
        self.gpu.queue.submit([encoder.finish()]);
        let cpu = started.elapsed();
        self.gpu
            .device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Device(e.to_string()))?;
        let wall = started.elapsed();
        let gpu = timer.as_ref().map(|t| t.read(&self.gpu)).transpose()?;
        if timer.is_some() {
            self.timer = timer;
        }
        self.check()?;
        Ok(FrameTiming { cpu, wall, gpu })
    }

    /// Draws one frame and returns its pixels.
    pub fn render(&mut self) -> Result<RgbaImage, RenderError> {
        self.render_divided(1)
    }

    /// Draws one frame `divisor` times smaller, scaled up to the frame's size, as the viewer
    /// shows it while the camera moves, and returns its pixels.
    pub fn render_divided(&mut self, divisor: u32) -> Result<RgbaImage, RenderError> {
        let encoder = self.record_frame(None, divisor);
        let image = self
            .target
            .read_back(&self.gpu.device, &self.gpu.queue, encoder)?;
        self.check()?;
        Ok(image)
    }

    /// Draws one frame of a [`Self::probing`] renderer and returns its unclamped pixels.
    pub fn render_float(&mut self) -> Result<Vec<[f32; 4]>, RenderError> {
        let encoder = self.record_frame(None, 1);
        let pixels = self
            .target
            .read_back_float(&self.gpu.device, &self.gpu.queue, encoder)?;
        self.check()?;
        Ok(pixels)
    }

    /// Fails with what the device refused or reported during the frame just drawn.
    fn check(&mut self) -> Result<(), RenderError> {
        let problems = self.world.resource_mut::<PhongRenderer>().take_problems();
        if problems.is_empty() {
            Ok(())
        } else {
            Err(RenderError::Gpu(problems.join("; ")))
        }
    }
}

/// How long one frame took: the CPU's part (systems, uploads, recording, submit), the wall time
/// of all that and the wait for the GPU, and the pass's own GPU time where the adapter has
/// timestamp queries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTiming {
    pub cpu: std::time::Duration,
    pub wall: std::time::Duration,
    pub gpu: Option<std::time::Duration>,
}

/// Renders a loaded scene once, at scene time zero, on a fresh headless device.
pub fn render_scene(
    scene: &LoadedScene,
    settings: RenderSettings,
) -> Result<RgbaImage, RenderError> {
    render_scene_at(Gpu::headless()?, scene, settings, 0.0)
}

/// Renders a loaded scene once, at `seconds` of scene time, on `gpu`.
pub fn render_scene_at(
    gpu: Gpu,
    scene: &LoadedScene,
    settings: RenderSettings,
    seconds: f64,
) -> Result<RgbaImage, RenderError> {
    let mut renderer = SceneRenderer::new(gpu, scene, settings)?;
    renderer.set_time(seconds);
    renderer.render()
}

/// Hands the memory freed so far back to the system. A loaded scene is millions of small
/// allocations; freed, most of them stay with the C allocator, which would count toward the
/// peak again when the GPU driver (lavapipe's, on the CPU) asks the system for its own.
pub(crate) fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim takes a byte count to keep and touches only the allocator's free
    // lists, which it locks.
    unsafe {
        libc::malloc_trim(0);
    }
}
