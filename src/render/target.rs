//! What a frame draws into: the target's formats, the attachments beside the output texture
//! (multisampled colour, depth), and the views one draw of the pass writes to. Shared by the
//! window and offscreen rendering.

use crate::core::color::ColorMode;

/// Reversed-Z depth needs a float buffer: see `Camera::projection`.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What the pass draws into.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TargetFormat {
    pub color: wgpu::TextureFormat,
    pub sample_count: u32,
}

impl TargetFormat {
    /// The colour format for a scene's colour mode: an sRGB target encodes on write.
    pub fn for_mode(mode: ColorMode, sample_count: u32) -> Self {
        Self {
            color: eight_bit_format(mode),
            sample_count,
        }
    }
}

/// The 8-bit format of targets and textures in a colour mode: sRGB formats decode on read
/// and encode on write, plain ones pass values through.
pub(super) fn eight_bit_format(mode: ColorMode) -> wgpu::TextureFormat {
    match mode {
        ColorMode::Direct => wgpu::TextureFormat::Rgba8Unorm,
        ColorMode::Srgb => wgpu::TextureFormat::Rgba8UnormSrgb,
    }
}

/// What a frame draws into besides its output texture: a multisampled colour buffer (where
/// asked) and depth, at one size. Shared by offscreen targets and the window.
pub struct Attachments {
    pub size: (u32, u32),
    multisampled: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

pub(super) fn texture(
    device: &wgpu::Device,
    label: &str,
    format: wgpu::TextureFormat,
    sample_count: u32,
    usage: wgpu::TextureUsages,
    size: (u32, u32),
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

impl Attachments {
    pub fn new(device: &wgpu::Device, format: TargetFormat, size: (u32, u32)) -> Self {
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let view = |t: wgpu::Texture| t.create_view(&Default::default());
        let multisampled = (format.sample_count > 1).then(|| {
            view(texture(
                device,
                "colour (multisampled)",
                format.color,
                format.sample_count,
                attachment,
                size,
            ))
        });
        let depth = view(texture(
            device,
            "depth",
            DEPTH_FORMAT,
            format.sample_count,
            attachment,
            size,
        ));
        Self {
            size,
            multisampled,
            depth,
        }
    }

    /// Where a frame whose result lands in `output` draws.
    pub fn views<'a>(&'a self, output: &'a wgpu::TextureView) -> FrameViews<'a> {
        let (color, resolve) = match &self.multisampled {
            Some(ms) => (ms, Some(output)),
            None => (output, None),
        };
        FrameViews {
            color,
            resolve,
            depth: &self.depth,
            size: self.size,
            timestamps: None,
        }
    }
}

/// What one draw of the Phong pass writes to.
#[derive(Clone, Copy)]
pub struct FrameViews<'a> {
    /// The view drawn into (multisampled where asked).
    pub color: &'a wgpu::TextureView,
    /// The single-sample view `color` resolves to, when multisampled.
    pub resolve: Option<&'a wgpu::TextureView>,
    pub depth: &'a wgpu::TextureView,
    pub size: (u32, u32),
    /// Where to write GPU timestamps at the start and end of the pass (indices 0 and 1).
    pub timestamps: Option<&'a wgpu::QuerySet>,
}
