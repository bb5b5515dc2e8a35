//! Rendering: device setup ([`gpu`]), the Phong pass and its uploads ([`phong`]), what a frame
//! draws into ([`target`]), offscreen targets and readback ([`offscreen`]), frames drawn small
//! and scaled up while the camera moves ([`preview`]), and a World ready to draw headless
//! ([`scene_renderer`]).
//!
//! Reads components and resources of the World and owns every wgpu object. It never opens a
//! file: what it draws arrives through `ecs`.

pub mod gpu;
pub(crate) mod gpu_types;
pub mod offscreen;
pub mod phong;
pub mod preview;
pub mod scene_renderer;
pub mod target;
mod timer;

use bevy_ecs::prelude::*;

use crate::ecs::Propagate;
pub use gpu::Gpu;
pub use offscreen::{OffscreenTarget, read_texture};
pub use phong::{Lighting, PhongRenderer, UploadStats};
pub use scene_renderer::{FrameTiming, SceneRenderer, render_scene, render_scene_at};
pub use target::{Attachments, FrameViews, TargetFormat};

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter found: {0} (on a machine without a GPU, install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)"
    )]
    NoAdapter(String),
    #[error("the graphics device failed: {0}")]
    Device(String),
    /// Something the device refused or could not hold while drawing; what else there was to
    /// draw is still drawn.
    #[error("the graphics device could not draw everything: {0}")]
    Gpu(String),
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
    /// Anisotropic texture filtering (up to 16 samples along a stretched footprint), where the
    /// adapter has it. On by default; the f64 reference filters isotropically, so comparisons
    /// with it turn this off.
    pub anisotropic: bool,
    /// Draws that share pipeline and maps go to the device as one multi-draw, where it has
    /// them. On by default; off, each batch is a draw call of its own (what `phong bench
    /// frame` compares against).
    pub multi_draw: bool,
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
            anisotropic: true,
            multi_draw: true,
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
