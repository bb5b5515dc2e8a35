//! Rendering into textures instead of a window, and reading the pixels back.

use image::RgbaImage;

use super::RenderError;
use super::phong::{DEPTH_FORMAT, TargetFormat};

/// Colour (multisampled where asked), its single-sample resolve, and depth, at one size.
pub struct OffscreenTarget {
    pub size: (u32, u32),
    multisampled: Option<wgpu::TextureView>,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    depth: wgpu::TextureView,
}

impl OffscreenTarget {
    pub fn new(device: &wgpu::Device, format: TargetFormat, size: (u32, u32)) -> Self {
        let texture = |label, format, sample_count, usage| {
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
        };
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let attachment = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let resolved = texture(
            "colour",
            format.color,
            1,
            attachment | wgpu::TextureUsages::COPY_SRC,
        );
        let multisampled = (format.sample_count > 1).then(|| {
            view(&texture(
                "colour (multisampled)",
                format.color,
                format.sample_count,
                attachment,
            ))
        });
        let depth = view(&texture(
            "depth",
            DEPTH_FORMAT,
            format.sample_count,
            attachment,
        ));
        Self {
            size,
            multisampled,
            resolved_view: view(&resolved),
            resolved,
            depth,
        }
    }

    /// The view to draw into, the view it resolves to (if multisampled), and depth.
    pub fn views(
        &self,
    ) -> (
        &wgpu::TextureView,
        Option<&wgpu::TextureView>,
        &wgpu::TextureView,
    ) {
        match &self.multisampled {
            Some(ms) => (ms, Some(&self.resolved_view), &self.depth),
            None => (&self.resolved_view, None, &self.depth),
        }
    }

    /// Copies the resolved colour to the CPU after `encoder`'s work.
    pub fn read_back(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        mut encoder: wgpu::CommandEncoder,
    ) -> Result<RgbaImage, RenderError> {
        let (width, height) = self.size;
        let row_bytes = width * 4;
        let padded_row = row_bytes.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            self.resolved.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded_row),
                    rows_per_image: Some(height),
                },
            },
            self.resolved.size(),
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
        Ok(RgbaImage::from_raw(width, height, pixels)
            .expect("the buffer holds width x height pixels"))
    }
}
