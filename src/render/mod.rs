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
pub use offscreen::{Attachments, OffscreenTarget, read_texture};
pub use phong::{PhongRenderer, TargetFormat};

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
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 800,
            height: 600,
            msaa: 4,
        }
    }
}

impl RenderSettings {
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
        mut world: World,
        settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        settings.validate()?;
        let color_mode = world
            .get_resource::<crate::ecs::components::SceneLook>()
            .map_or_else(Default::default, |look| look.color);
        let format = TargetFormat::for_mode(color_mode, settings.msaa);
        world.insert_resource(PhongRenderer::new(
            &gpu.device,
            &gpu.queue,
            format,
            color_mode,
        ));
        let mut schedule = ecs::frame_schedule();
        add_systems(&mut schedule);
        let target = OffscreenTarget::new(&gpu.device, format, (settings.width, settings.height));
        Ok(Self {
            gpu,
            world,
            schedule,
            target,
        })
    }

    /// Sets the scene time the next frame shows.
    pub fn set_time(&mut self, seconds: f64) {
        self.world
            .resource_mut::<crate::ecs::components::SceneClock>()
            .seconds = seconds;
    }

    /// Runs one frame of systems, draws, and returns the pixels.
    pub fn render(&mut self) -> Result<RgbaImage, RenderError> {
        self.schedule.run(&mut self.world);
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let (color, resolve, depth) = self.target.views();
        let size = self.target.attachments.size;
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, color, resolve, depth, size);
            });
        self.target
            .read_back(&self.gpu.device, &self.gpu.queue, encoder)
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
