//! Map images on the GPU: made and written whole where nothing stands in for them, or written a
//! share at a time over frames where a hot reload replaced an image the parts drew. An 8192²
//! texture holds 341 MB of levels, and writing them in one frame stalled the viewer for half a
//! second; streamed, the parts draw the copy it replaced (its stand-in) until the new one is
//! whole, and each frame writes at most [`BYTES_PER_FRAME`] of it.
//!
//! One frame still pays more: wgpu zero-fills a level before the first write that covers only
//! part of it (WebGPU forbids reading what was never written, and wgpu tracks it per level). A
//! GPU does that in well under a millisecond; on lavapipe it is CPU work, and the frame that
//! starts an 8192² image took 200–240 ms against 40. wgpu 30 cannot be told a texture will be
//! written whole before it is read (`Texture::mark_externally_initialized` came later), and the
//! ways round it made a worse frame here: copying the stand-in over the new texture first
//! (285 ms), writing level 0 whole (422 ms), or a texture wgpu clears with a render pass
//! (792 ms).

use std::sync::Arc;

use crate::core::color::ColorMode;
use crate::core::mipmaps;
use crate::core::texture::{MipChain, TextureImage};
use crate::render::Gpu;
use crate::render::target::eight_bit_format;

/// How much of streamed images a frame writes: an 8192² image's 341 MB in 11 frames. On lavapipe
/// a frame that writes its share took no longer than one that does not (`phong bench reload`),
/// where writing the image whole took 493 ms.
pub(super) const BYTES_PER_FRAME: u64 = 32 << 20;

/// A map's texture with room for every level of `image`, stored as `mode` reads it; nothing
/// written yet.
pub(super) fn map_texture(gpu: &Gpu, image: &TextureImage, mode: ColorMode) -> wgpu::Texture {
    gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("map"),
        size: wgpu::Extent3d {
            width: image.width,
            height: image.height,
            depth_or_array_layers: 1,
        },
        mip_level_count: mipmaps::level_count(image.width, image.height),
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: eight_bit_format(mode),
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    })
}

/// Writes `image`'s every level into `texture`, made by [`map_texture`] in `mode`: its levels
/// below come from the image, where the loader made them off the frame thread.
pub(super) fn write_whole(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    image: &TextureImage,
    mode: ColorMode,
) {
    let chain = image.mip_chain(mode);
    for level in 0..mipmaps::level_count(image.width, image.height) {
        let (_, height) = level_size(image, level);
        write_rows(
            gpu,
            texture,
            image,
            (level, level_texels(image, &chain, level)),
            0..height,
        );
    }
}

/// One image's copy being written over frames, and where it has got to.
pub(super) struct Stream {
    /// Where the copy goes: the image's place in the renderer's list, and which copy of it
    /// (as colour or as data).
    pub image: usize,
    pub copy: usize,
    source: Arc<TextureImage>,
    chain: MipChain,
    pub texture: wgpu::Texture,
    /// The next level and row of it to write.
    level: u32,
    row: u32,
}

impl Stream {
    /// A stream of `source`'s copy `copy`, stored as `mode` reads it, into a new texture.
    pub fn new(
        gpu: &Gpu,
        (image, copy): (usize, usize),
        source: Arc<TextureImage>,
        mode: ColorMode,
    ) -> Self {
        Self {
            image,
            copy,
            chain: source.mip_chain(mode),
            texture: map_texture(gpu, &source, mode),
            source,
            level: 0,
            row: 0,
        }
    }

    /// Writes the next rows, whole rows of at most `budget` bytes (at least one row); returns
    /// the bytes written.
    pub fn advance(&mut self, gpu: &Gpu, budget: u64) -> u64 {
        let mut written = 0;
        let levels = mipmaps::level_count(self.source.width, self.source.height);
        while self.level < levels && (written == 0 || written < budget) {
            let (width, height) = level_size(&self.source, self.level);
            let row_bytes = u64::from(width) * 4;
            let rows = ((budget - written.min(budget)) / row_bytes).clamp(1, u64::from(height));
            let end = (self.row + rows as u32).min(height);
            let texels = level_texels(&self.source, &self.chain, self.level);
            write_rows(
                gpu,
                &self.texture,
                &self.source,
                (self.level, texels),
                self.row..end,
            );
            written += u64::from(end - self.row) * row_bytes;
            self.row = end;
            if self.row == height {
                (self.level, self.row) = (self.level + 1, 0);
            }
        }
        written
    }

    pub fn is_whole(&self) -> bool {
        self.level == mipmaps::level_count(self.source.width, self.source.height)
    }
}

fn level_size(image: &TextureImage, level: u32) -> (u32, u32) {
    (
        (image.width >> level).max(1),
        (image.height >> level).max(1),
    )
}

/// The texels of `level`: the image's own, or its chain's.
fn level_texels<'a>(image: &'a TextureImage, chain: &'a MipChain, level: u32) -> &'a [u8] {
    match level {
        0 => &image.rgba,
        below => &chain[below as usize - 1],
    }
}

/// Writes `rows` of one level of `image` (its number and texels) into `texture`.
fn write_rows(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    image: &TextureImage,
    (level, texels): (u32, &[u8]),
    rows: std::ops::Range<u32>,
) {
    let (width, _) = level_size(image, level);
    let row_bytes = width as usize * 4;
    gpu.queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: level,
            origin: wgpu::Origin3d {
                x: 0,
                y: rows.start,
                z: 0,
            },
            aspect: wgpu::TextureAspect::All,
        },
        &texels[rows.start as usize * row_bytes..rows.end as usize * row_bytes],
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width * 4),
            rows_per_image: Some(rows.len() as u32),
        },
        wgpu::Extent3d {
            width,
            height: rows.len() as u32,
            depth_or_array_layers: 1,
        },
    );
}
