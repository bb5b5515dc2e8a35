//! A texture's mip chain: each level half the size of the one above (at least 1), each texel
//! the mean of the texels above it that it covers (a 2x2 block, or 3 texels with a third of a
//! texel's weight each side where a size is odd), averaged in linear light for an sRGB texture
//! so a minified pattern keeps its brightness. Levels are kept in f32 until each is stored, so
//! rounding does not pile up down the chain; the first is read from the image's bytes as it is
//! averaged, so no f32 copy of the whole image (16 bytes a texel: 4 GiB for a 16384-square
//! texture) is ever made. Pure image arithmetic: the loader builds a scene's chains as it reads
//! the images (`TextureImage::mip_chain`), so no frame waits on one.

use std::sync::OnceLock;

use crate::core::color::{ColorMode, linear_to_srgb, srgb_to_linear};

/// How many levels a `width` x `height` texture has, down to 1x1.
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// For each texel of the level below a row of `n`: the texels above it and the share of it
/// each covers.
fn footprints(n: usize) -> Vec<Vec<(usize, f32)>> {
    let below = (n / 2).max(1);
    let scale = n as f64 / below as f64;
    (0..below)
        .map(|i| {
            let (start, end) = (i as f64 * scale, (i + 1) as f64 * scale);
            (start.floor() as usize..(end.ceil() as usize).min(n))
                .map(|j| {
                    let covered = end.min(j as f64 + 1.0) - start.max(j as f64);
                    (j, (covered / scale) as f32)
                })
                .filter(|(_, w)| *w > 0.0)
                .collect()
        })
        .collect()
}

/// Every level after the first of a `width` x `height` RGBA8 image, in order, as RGBA8 rows.
pub fn smaller_levels(width: u32, height: u32, rgba: &[u8], color: ColorMode) -> Vec<Vec<u8>> {
    // Each byte's linear value, looked up: alpha is coverage, never sRGB-encoded.
    let linear = |channel: usize| -> [f32; 256] {
        std::array::from_fn(|v| {
            let v = v as f64 / 255.0;
            (match color {
                ColorMode::Srgb if channel < 3 => srgb_to_linear(v),
                _ => v,
            }) as f32
        })
    };
    let mut levels = Vec::new();
    if level_count(width, height) < 2 {
        return levels;
    }
    let (colour, alpha) = (linear(0), linear(3));
    let steps = [
        ByteSteps::of(color == ColorMode::Srgb),
        ByteSteps::of(false),
    ];
    let encode = |level: &[f32]| -> Vec<u8> {
        level
            .iter()
            .enumerate()
            .map(|(i, &v)| steps[usize::from(i % 4 == 3)].byte(v))
            .collect()
    };
    let first = |i: usize| {
        let table = if i % 4 < 3 { &colour } else { &alpha };
        table[usize::from(rgba[i])]
    };
    let (mut above, mut below_width, mut below_height) =
        average_down(first, width as usize, height as usize);
    levels.push(encode(&above));
    for _ in 2..level_count(width, height) {
        (above, below_width, below_height) = average_down(|i| above[i], below_width, below_height);
        levels.push(encode(&above));
    }
    levels
}

/// The byte a channel value is stored as: sRGB-encoded for a colour channel of an sRGB image,
/// as it is otherwise.
fn stored_byte(v: f32, srgb: bool) -> u8 {
    let v = if srgb {
        linear_to_srgb(f64::from(v))
    } else {
        f64::from(v)
    };
    (v * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Where [`stored_byte`] steps up: for each byte from 1 to 255, the least value stored as that
/// byte or above. A value's byte is then found among the 255 steps (8 comparisons) rather than
/// worked out: `powf` and `round` were half the time of averaging an image down, and the bytes
/// are the same, to the bit.
struct ByteSteps([f32; 255]);

impl ByteSteps {
    /// The steps of sRGB-encoded bytes or of bytes as they are, found once for the process.
    fn of(srgb: bool) -> &'static Self {
        static STEPS: [OnceLock<ByteSteps>; 2] = [OnceLock::new(), OnceLock::new()];
        STEPS[usize::from(srgb)].get_or_init(|| Self::find(|v| stored_byte(v, srgb)))
    }

    fn find(byte: impl Fn(f32) -> u8) -> Self {
        Self(std::array::from_fn(|below| {
            let wanted = below as u8 + 1;
            // Non-negative floats sort as their bits do: search the bits up to infinity.
            let (mut lo, mut hi) = (0u32, f32::INFINITY.to_bits());
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if byte(f32::from_bits(mid)) >= wanted {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            f32::from_bits(lo)
        }))
    }

    fn byte(&self, v: f32) -> u8 {
        self.0.partition_point(|&step| step <= v) as u8
    }
}

/// The level below a `width` x `height` one whose texel channel `i` (RGBA, row by row) is
/// `above(i)`, with its size.
fn average_down(
    above: impl Fn(usize) -> f32,
    width: usize,
    height: usize,
) -> (Vec<f32>, usize, usize) {
    let (xs, ys) = (footprints(width), footprints(height));
    let mut level = vec![0.0f32; xs.len() * ys.len() * 4];
    for (y, rows) in ys.iter().enumerate() {
        for (x, columns) in xs.iter().enumerate() {
            for &(sy, wy) in rows {
                for &(sx, wx) in columns {
                    for c in 0..4 {
                        level[(y * xs.len() + x) * 4 + c] +=
                            above((sy * width + sx) * 4 + c) * wx * wy;
                    }
                }
            }
        }
    }
    (level, xs.len(), ys.len())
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
        let direct = smaller_levels(4, 2, &rgba, ColorMode::Direct);
        assert_eq!(direct.len(), 2);
        // Each 2x2 block: a black, a white and two red texels, averaged.
        assert_eq!(direct[0], [[191, 64, 64, 255], [191, 64, 64, 255]].concat());
        assert_eq!(direct[1], vec![191, 64, 64, 255]);
        // In linear light, a half-black, half-white block is 0.5 linear: 188 as sRGB, not 128.
        assert_eq!(
            smaller_levels(2, 1, &[k, w].concat(), ColorMode::Srgb)[0],
            vec![188, 188, 188, 255]
        );
    }

    #[test]
    fn bytes_found_among_the_steps_are_the_bytes_worked_out() {
        for srgb in [false, true] {
            let steps = ByteSteps::of(srgb);
            let spread = (0..=1_000_000).map(|k| k as f32 / 800_000.0 - 0.1);
            // And each step with the floats on either side of it.
            let at_steps = steps.0.iter().flat_map(|step| {
                let bits = step.to_bits();
                (bits.saturating_sub(3)..=bits + 3).map(f32::from_bits)
            });
            for v in spread.chain(at_steps).chain([f32::INFINITY, -0.0, 2.0]) {
                assert_eq!(steps.byte(v), stored_byte(v, srgb), "sRGB {srgb} at {v:e}");
            }
        }
    }

    #[test]
    fn odd_sizes_are_averaged_over_every_texel() {
        // 3x1 of 0, 90, 255: its one texel below is their mean, 115.
        let row = [[0, 0, 0, 255], [90, 90, 90, 255], [255, 255, 255, 255]].concat();
        assert_eq!(
            smaller_levels(3, 1, &row, ColorMode::Direct),
            [vec![115, 115, 115, 255]]
        );
        // 5x5 with one white texel among black: every level keeps the mean, 255 / 25 = 10.2,
        // down to the last (5, 2, 1).
        let mut rgba = vec![0u8; 5 * 5 * 4];
        rgba[(2 * 5 + 4) * 4..(2 * 5 + 4) * 4 + 3].fill(255);
        for texel in rgba.chunks_exact_mut(4) {
            texel[3] = 255;
        }
        let levels = smaller_levels(5, 5, &rgba, ColorMode::Direct);
        assert_eq!(levels.len(), 2);
        let mean = |level: &[u8]| {
            let texels = level.len() / 4;
            level.chunks_exact(4).map(|t| f64::from(t[0])).sum::<f64>() / texels as f64
        };
        assert!(
            (mean(&levels[0]) - 10.2).abs() < 0.5,
            "{}",
            mean(&levels[0])
        );
        assert_eq!(levels[1][0], 10);
    }
}
