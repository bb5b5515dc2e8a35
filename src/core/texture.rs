//! Texture images as decoded pixels, ready to copy into a GPU texture, with the mip chains
//! made from them.

use std::sync::{Arc, OnceLock};

use crate::core::color::ColorMode;
use crate::core::mipmaps;

/// Decoded RGBA8 pixels, rows top to bottom. An image is not changed once made: parts share it
/// behind an `Arc`, and its mip chains are kept with it.
#[derive(Debug)]
pub struct TextureImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
    /// The levels below the image (`mipmaps::smaller_levels`), averaged in linear light and as
    /// stored: each made once, by the loader for the way the scene reads the image, and by an
    /// upload only for another (after a switch of colour mode).
    chains: [OnceLock<MipChain>; 2],
}

/// Every level of a mip chain after the first, in order, as RGBA8 rows.
pub type MipChain = Arc<Vec<Vec<u8>>>;

impl TextureImage {
    pub fn new(width: u32, height: u32, rgba: Vec<u8>) -> Self {
        Self {
            width,
            height,
            rgba,
            chains: Default::default(),
        }
    }

    /// The levels below the image as `mode` averages them, made the first time they are asked
    /// for.
    pub fn mip_chain(&self, mode: ColorMode) -> MipChain {
        self.chains[Self::chain_index(mode)]
            .get_or_init(|| {
                Arc::new(mipmaps::smaller_levels(
                    self.width,
                    self.height,
                    &self.rgba,
                    mode,
                ))
            })
            .clone()
    }

    /// The image as a mask of how much of a surface it covers, in red, green and blue (opaque):
    /// its alpha channel where some pixel is not opaque, else its grey level (the mean of red,
    /// green and blue), as masks without alpha are drawn. A map reads it as data.
    pub fn coverage_mask(&self) -> Self {
        let has_alpha = self.rgba.chunks_exact(4).any(|texel| texel[3] < 255);
        let rgba = self
            .rgba
            .chunks_exact(4)
            .flat_map(|texel| {
                let coverage = if has_alpha {
                    texel[3]
                } else {
                    ((u16::from(texel[0]) + u16::from(texel[1]) + u16::from(texel[2]) + 1) / 3)
                        as u8
                };
                [coverage, coverage, coverage, 255]
            })
            .collect();
        Self::new(self.width, self.height, rgba)
    }

    /// The image as a height map (its grey level, 0 to 1, times `scale`, in texels) made a
    /// tangent-space normal map: at each texel the normal of the relief, from the heights of
    /// its neighbours on either side (wrapping round at the edges, as the map repeats), encoded
    /// as normal maps are (−1..1 as 0..255). Rows run top to bottom and `v` upward, so the
    /// bitangent's slope is taken from the row below to the row above.
    pub fn normals_from_heights(&self, scale: f32) -> Self {
        let (width, height) = (self.width as usize, self.height as usize);
        let height_at = |x: usize, y: usize| {
            let texel = &self.rgba[4 * (y * width + x)..];
            (f32::from(texel[0]) + f32::from(texel[1]) + f32::from(texel[2])) / (3.0 * 255.0)
        };
        let encode = |n: f32| (((n * 0.5 + 0.5) * 255.0).round()).clamp(0.0, 255.0) as u8;
        let mut rgba = Vec::with_capacity(self.rgba.len());
        for y in 0..height {
            let (above, below) = ((y + height - 1) % height, (y + 1) % height);
            for x in 0..width {
                let (left, right) = ((x + width - 1) % width, (x + 1) % width);
                let along_u = (height_at(right, y) - height_at(left, y)) / 2.0;
                let along_v = (height_at(x, above) - height_at(x, below)) / 2.0;
                let normal = glam::Vec3::new(-scale * along_u, -scale * along_v, 1.0)
                    .try_normalize()
                    .unwrap_or(glam::Vec3::Z);
                rgba.extend([encode(normal.x), encode(normal.y), encode(normal.z), 255]);
            }
        }
        Self::new(self.width, self.height, rgba)
    }

    /// Whether the levels for `mode` are made already.
    pub fn has_mip_chain(&self, mode: ColorMode) -> bool {
        self.chains[Self::chain_index(mode)].get().is_some()
    }

    fn chain_index(mode: ColorMode) -> usize {
        usize::from(mode == ColorMode::Srgb)
    }
}

/// A copy is of the pixels: its chains are made again, should the copy's pixels change.
impl Clone for TextureImage {
    fn clone(&self) -> Self {
        Self::new(self.width, self.height, self.rgba.clone())
    }
}

/// Images are equal when their pixels are, whichever chains each has made.
impl PartialEq for TextureImage {
    fn eq(&self, other: &Self) -> bool {
        (self.width, self.height, &self.rgba) == (other.width, other.height, &other.rgba)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_coverage_mask_is_the_alpha_channel_or_else_the_grey_level() {
        let with_alpha = TextureImage::new(2, 1, vec![10, 20, 30, 0, 200, 200, 200, 128]);
        assert_eq!(
            with_alpha.coverage_mask().rgba,
            [0, 0, 0, 255, 128, 128, 128, 255]
        );
        let opaque = TextureImage::new(2, 1, vec![10, 20, 30, 255, 255, 0, 1, 255]);
        assert_eq!(
            opaque.coverage_mask().rgba,
            [20, 20, 20, 255, 85, 85, 85, 255]
        );
    }

    #[test]
    fn a_height_ramp_gives_the_normal_of_its_slope() {
        // Heights 0, 51, 102, 153 (0, 0.2, 0.4, 0.6) rising to the right, the same in each row:
        // in the middle, 0.2 a texel times 2.5 is a slope of 0.5 along u, none along v.
        let grey = |g: u8| [g, g, g, 255];
        let row: Vec<u8> = [0, 51, 102, 153].into_iter().flat_map(grey).collect();
        let image = TextureImage::new(4, 2, row.repeat(2));
        let normals = image.normals_from_heights(2.5);
        let expected = glam::Vec3::new(-0.5, 0.0, 1.0).normalize();
        let decode = |x: usize| {
            let t = &normals.rgba[4 * x..4 * x + 3];
            glam::Vec3::new(t[0].into(), t[1].into(), t[2].into()) / 255.0 * 2.0 - 1.0
        };
        for x in [1, 2] {
            assert!((decode(x) - expected).length() < 0.01, "{x}: {}", decode(x));
        }
        // The left edge wraps round to the right one: from 0.6 there down to 0.2, a slope of
        // -0.2 a texel, tilting the normal toward +u.
        let wrapped = glam::Vec3::new(0.5, 0.0, 1.0).normalize();
        assert!((decode(0) - wrapped).length() < 0.01, "{}", decode(0));
        // Rising upward (toward the top row) tilts the normal down along v.
        let column: Vec<u8> = [200, 100, 0].into_iter().flat_map(grey).collect();
        let upward = TextureImage::new(1, 3, column).normals_from_heights(1.0);
        assert!(upward.rgba[4 + 1] < 128, "{:?}", &upward.rgba[4..8]);
    }

    #[test]
    fn a_chain_is_made_once_per_mode_and_not_carried_by_a_copy() {
        let image = TextureImage::new(2, 2, [0, 64, 128, 255].repeat(4));
        assert!(!image.has_mip_chain(ColorMode::Srgb));
        let chain = image.mip_chain(ColorMode::Srgb);
        assert_eq!(
            *chain,
            mipmaps::smaller_levels(2, 2, &image.rgba, ColorMode::Srgb)
        );
        assert!(Arc::ptr_eq(&chain, &image.mip_chain(ColorMode::Srgb)));
        assert!(!image.has_mip_chain(ColorMode::Direct), "each mode its own");
        let copy = image.clone();
        assert_eq!(copy, image);
        assert!(!copy.has_mip_chain(ColorMode::Srgb));
    }
}
