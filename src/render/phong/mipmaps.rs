//! A texture's mip chain, built on upload: each level half the size of the one above (at least
//! 1), each texel the mean of the 2x2 texels above it, averaged in linear light for an sRGB
//! texture so a minified pattern keeps its brightness.

use crate::core::color::{ColorMode, linear_to_srgb, srgb_to_linear};
use crate::core::texture::TextureImage;

/// How many levels a `width` x `height` texture has, down to 1x1.
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Every level after the first, in order, as RGBA8 rows.
pub fn smaller_levels(image: &TextureImage, color: ColorMode) -> Vec<Vec<u8>> {
    let to_linear: Vec<f32> = (0..=255u8)
        .map(|v| {
            let v = f64::from(v) / 255.0;
            (match color {
                ColorMode::Direct => v,
                ColorMode::Srgb => srgb_to_linear(v),
            }) as f32
        })
        .collect();
    let back = |linear: f32| {
        let v = match color {
            ColorMode::Direct => f64::from(linear),
            ColorMode::Srgb => linear_to_srgb(f64::from(linear)),
        };
        (v * 255.0).round().clamp(0.0, 255.0) as u8
    };
    let mut levels = Vec::new();
    let (mut width, mut height) = (image.width as usize, image.height as usize);
    let mut above = image.rgba.clone();
    for _ in 1..level_count(image.width, image.height) {
        let (w, h) = ((width / 2).max(1), (height / 2).max(1));
        let mut level = vec![0u8; w * h * 4];
        for y in 0..h {
            for x in 0..w {
                // The 2x2 block above, or its one row or column where the level above has only one.
                let xs = [2 * x, (2 * x + 1).min(width - 1)];
                let ys = [2 * y, (2 * y + 1).min(height - 1)];
                for c in 0..4 {
                    let sum: f32 = ys
                        .iter()
                        .flat_map(|&sy| xs.iter().map(move |&sx| (sy * width + sx) * 4 + c))
                        .map(|i| {
                            // Alpha is coverage, never sRGB-encoded.
                            if c == 3 {
                                f32::from(above[i]) / 255.0
                            } else {
                                to_linear[above[i] as usize]
                            }
                        })
                        .sum();
                    let mean = sum / 4.0;
                    level[(y * w + x) * 4 + c] = if c == 3 {
                        (mean * 255.0).round() as u8
                    } else {
                        back(mean)
                    };
                }
            }
        }
        levels.push(level.clone());
        above = level;
        (width, height) = (w, h);
    }
    levels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_halves_down_to_one_texel_and_averages_each_block() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(256, 256), 9);
        assert_eq!(level_count(5, 3), 3);
        // A 4x2 image: black and white columns, then a red texel row.
        let (k, w, r) = ([0, 0, 0, 255], [255, 255, 255, 255], [255, 0, 0, 255]);
        let rgba = [k, w, k, w, r, r, r, r].concat();
        let image = TextureImage {
            width: 4,
            height: 2,
            rgba,
        };
        let direct = smaller_levels(&image, ColorMode::Direct);
        assert_eq!(direct.len(), 2);
        // Each 2x2 block: two black, a white, a red texel, averaged.
        assert_eq!(direct[0], [[191, 64, 64, 255], [191, 64, 64, 255]].concat());
        assert_eq!(direct[1], vec![191, 64, 64, 255]);
        // In linear light, a half-black, half-white block is 0.5 linear: 188 as sRGB, not 128.
        let grey = TextureImage {
            width: 2,
            height: 1,
            rgba: [k, w].concat(),
        };
        assert_eq!(
            smaller_levels(&grey, ColorMode::Srgb)[0],
            vec![188, 188, 188, 255]
        );
    }
}
