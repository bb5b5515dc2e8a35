//! The window's surface, as wgpu's example framework wraps it: the configuration and the
//! attachments that match it, resizing, a format per colour mode, and acquiring the next frame
//! with reconfigure-and-retry.
//!
//! The one owner of the surface: nothing else configures it. A change of size or format is
//! recorded when it is asked for and applied at the next [`WindowSurface::acquire`], the one
//! moment no frame of the surface can be held (wgpu refuses to configure a surface whose frame
//! is alive, and leaves it unconfigured).

use std::sync::Arc;

use winit::dpi::PhysicalSize;
use winit::window::Window;

use super::ViewerError;
use crate::core::color::ColorMode;
use crate::render::{Attachments, FrameViews, Gpu, TargetFormat};

pub(super) struct WindowSurface {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    target: TargetFormat,
    attachments: Attachments,
    msaa: u32,
    /// `config` or `target` changed since the surface was last configured.
    stale: bool,
}

/// What acquiring the next frame gave.
pub(super) enum Acquired {
    Frame(wgpu::SurfaceTexture),
    /// No frame this time (a timeout, a surface that would not come back after reconfiguring):
    /// draw again a little later. Says why.
    Retry(String),
    /// The window is hidden: nothing to draw until it shows again, which winit reports.
    Hidden,
}

impl WindowSurface {
    pub fn new(
        gpu: &Gpu,
        window: Arc<Window>,
        surface: wgpu::Surface<'static>,
        mode: ColorMode,
        msaa: u32,
    ) -> Result<Self, ViewerError> {
        let config = surface_config(&surface, gpu, mode, window.inner_size())?;
        let target = target_format(gpu, config.format, msaa);
        Ok(Self {
            attachments: Attachments::new(&gpu.device, target, (config.width, config.height)),
            window,
            surface,
            config,
            target,
            msaa,
            stale: true,
        })
    }

    pub fn window(&self) -> &Window {
        &self.window
    }

    pub fn target(&self) -> TargetFormat {
        self.target
    }

    pub fn size(&self) -> (u32, u32) {
        (self.config.width, self.config.height)
    }

    /// Whether presented frames can be copied back (for screenshots).
    pub fn copyable(&self) -> bool {
        self.config.usage.contains(wgpu::TextureUsages::COPY_SRC)
    }

    pub fn views<'a>(&'a self, output: &'a wgpu::TextureView) -> FrameViews<'a> {
        self.attachments.views(output)
    }

    /// Follows the window's new size. A minimised window has no area: the old surface stays
    /// until it comes back. A window larger than the device's largest texture is drawn at that
    /// size, stretched.
    pub fn resize(&mut self, gpu: &Gpu, size: PhysicalSize<u32>) {
        if size.width == 0 || size.height == 0 {
            return;
        }
        let largest = gpu.device.limits().max_texture_dimension_2d;
        self.config.width = size.width.min(largest);
        self.config.height = size.height.min(largest);
        self.stale = true;
        self.window.request_redraw();
    }

    /// Switches to the surface format of another colour mode from the next frame on; returns
    /// the target the pass must draw into then.
    pub fn set_color_mode(
        &mut self,
        gpu: &Gpu,
        mode: ColorMode,
    ) -> Result<TargetFormat, ViewerError> {
        let size = PhysicalSize::new(self.config.width, self.config.height);
        self.config = surface_config(&self.surface, gpu, mode, size)?;
        self.target = target_format(gpu, self.config.format, self.msaa);
        self.stale = true;
        Ok(self.target)
    }

    /// The next frame to draw into, after applying what changed since the last one. An
    /// outdated surface is configured again and a lost one made again, then asked once more.
    pub fn acquire(&mut self, gpu: &Gpu) -> Acquired {
        for attempt in 0..2 {
            if self.stale {
                self.configure(gpu);
            }
            match self.surface.get_current_texture() {
                // A suboptimal frame still shows the scene; a resize event follows it.
                wgpu::CurrentSurfaceTexture::Success(frame)
                | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => return Acquired::Frame(frame),
                wgpu::CurrentSurfaceTexture::Occluded => return Acquired::Hidden,
                wgpu::CurrentSurfaceTexture::Timeout => {
                    return Acquired::Retry("the window's next frame timed out".into());
                }
                wgpu::CurrentSurfaceTexture::Outdated => self.stale = true,
                wgpu::CurrentSurfaceTexture::Lost => {
                    if let Err(e) = self.recreate(gpu) {
                        return Acquired::Retry(format!("the window's surface is lost: {e}"));
                    }
                }
                // The device said why (its error handler has it); configuring again is what
                // can mend a surface left unconfigured.
                wgpu::CurrentSurfaceTexture::Validation => {
                    self.stale = true;
                    return Acquired::Retry(
                        "the window's surface refused to give a frame (validation)".into(),
                    );
                }
            }
            log::debug!("surface reconfigured (attempt {attempt})");
        }
        Acquired::Retry("the window's surface stays outdated".into())
    }

    fn configure(&mut self, gpu: &Gpu) {
        self.surface.configure(&gpu.device, &self.config);
        self.attachments = Attachments::new(&gpu.device, self.target, self.size());
        self.stale = false;
    }

    fn recreate(&mut self, gpu: &Gpu) -> Result<(), wgpu::CreateSurfaceError> {
        self.surface = gpu.instance.create_surface(self.window.clone())?;
        self.stale = true;
        Ok(())
    }
}

/// The pass's target for a surface format, at the asked sample count where the format allows.
fn target_format(gpu: &Gpu, color: wgpu::TextureFormat, msaa: u32) -> TargetFormat {
    let supported = gpu
        .adapter
        .get_texture_format_features(color)
        .flags
        .sample_count_supported(msaa);
    TargetFormat {
        color,
        sample_count: if msaa > 1 && supported { msaa } else { 1 },
    }
}

/// The surface configuration for the colour mode: a plain 8-bit format for the original
/// program's direct look, an sRGB one for the linear pipeline. Configures nothing.
fn surface_config(
    surface: &wgpu::Surface<'_>,
    gpu: &Gpu,
    mode: ColorMode,
    size: PhysicalSize<u32>,
) -> Result<wgpu::SurfaceConfiguration, ViewerError> {
    let caps = surface.get_capabilities(&gpu.adapter);
    let wants_srgb = mode == ColorMode::Srgb;
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| {
            f.is_srgb() == wants_srgb
                && matches!(
                    f,
                    wgpu::TextureFormat::Bgra8Unorm
                        | wgpu::TextureFormat::Rgba8Unorm
                        | wgpu::TextureFormat::Bgra8UnormSrgb
                        | wgpu::TextureFormat::Rgba8UnormSrgb
                )
        })
        .or_else(|| caps.formats.first().copied())
        .ok_or_else(|| ViewerError::Other("the window offers no surface format".into()))?;
    // Screenshots copy the presented image back; where the surface cannot be copied, they are
    // drawn again offscreen.
    let usage =
        wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
    let config = wgpu::SurfaceConfiguration {
        usage,
        format,
        width: size.width.max(1),
        height: size.height.max(1),
        color_space: wgpu::SurfaceColorSpace::Auto,
        present_mode: wgpu::PresentMode::AutoVsync,
        desired_maximum_frame_latency: 2,
        alpha_mode: caps
            .alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: vec![],
    };
    Ok(config)
}
