//! Rendering into textures instead of a window, and reading the pixels back.

use image::RgbaImage;

use super::RenderError;
use super::target::{Attachments, FrameViews, TargetFormat, texture};

/// A frame's attachments plus a texture to read the result back from.
pub struct OffscreenTarget {
    pub attachments: Attachments,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
}

impl OffscreenTarget {
    pub fn new(device: &wgpu::Device, format: TargetFormat, size: (u32, u32)) -> Self {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let resolved = texture(device, "colour", format.color, 1, usage, size);
        Self {
            attachments: Attachments::new(device, format, size),
            resolved_view: resolved.create_view(&Default::default()),
            resolved,
        }
    }

    pub fn views(&self) -> FrameViews<'_> {
        self.attachments.views(&self.resolved_view)
    }

    /// Copies the resolved colour to the CPU after `encoder`'s work.
    pub fn read_back(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: wgpu::CommandEncoder,
    ) -> Result<RgbaImage, RenderError> {
        read_texture(device, queue, encoder, &self.resolved)
    }

    /// Copies an `Rgba32Float` target to the CPU after `encoder`'s work, unclamped.
    pub fn read_back_float(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: wgpu::CommandEncoder,
    ) -> Result<Vec<[f32; 4]>, RenderError> {
        if self.resolved.format() != wgpu::TextureFormat::Rgba32Float {
            return Err(RenderError::Settings(format!(
                "only Rgba32Float targets are read back unclamped, not {:?}",
                self.resolved.format()
            )));
        }
        let bytes = read_texture_bytes(device, queue, encoder, &self.resolved, 16)?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}

/// Copies a single-sample 8-bit RGBA or BGRA texture to the CPU after `encoder`'s work, as RGBA.
/// Any other format is refused: its pixels are not four bytes of colour.
pub fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    encoder: wgpu::CommandEncoder,
    texture: &wgpu::Texture,
) -> Result<RgbaImage, RenderError> {
    use wgpu::TextureFormat::{Bgra8Unorm, Bgra8UnormSrgb, Rgba8Unorm, Rgba8UnormSrgb};
    let swap_red_and_blue = match texture.format() {
        Rgba8Unorm | Rgba8UnormSrgb => false,
        Bgra8Unorm | Bgra8UnormSrgb => true,
        other => {
            return Err(RenderError::Settings(format!(
                "images in the {other:?} format cannot be read back as 8-bit RGBA"
            )));
        }
    };
    let mut pixels = read_texture_bytes(device, queue, encoder, texture, 4)?;
    if swap_red_and_blue {
        for pixel in pixels.chunks_exact_mut(4) {
            pixel.swap(0, 2);
        }
    }
    Ok(
        RgbaImage::from_raw(texture.width(), texture.height(), pixels)
            .expect("the buffer holds width x height pixels"),
    )
}

/// The texture's rows, tightly packed, after `encoder`'s work.
fn read_texture_bytes(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    mut encoder: wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    bytes_per_pixel: u32,
) -> Result<Vec<u8>, RenderError> {
    let (width, height) = (texture.width(), texture.height());
    let row_bytes = width * bytes_per_pixel;
    let padded_row = row_bytes.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(padded_row) * u64::from(height),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_row),
                rows_per_image: Some(height),
            },
        },
        texture.size(),
    );
    queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Device(e.to_string()))?;
    let mapped = slice
        .get_mapped_range()
        .map_err(|e| RenderError::Device(e.to_string()))?;
    let mut pixels = Vec::with_capacity((row_bytes * height) as usize);
    for row in mapped.chunks(padded_row as usize) {
        pixels.extend_from_slice(&row[..row_bytes as usize]);
    }
    drop(mapped);
    buffer.unmap();
    Ok(pixels)
}
