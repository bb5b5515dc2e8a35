//! Texture sampling as the GPU's sampler does it, in f64: each image's mip chain built on the
//! CPU (texels decoded to linear light in Srgb mode), read with trilinear filtering and repeat.
//! Written here again rather than taken from the renderer's mip builder: the reference shares
//! no code with the wgpu path. Knows images and coordinates only, nothing of the scene.

use glam::{DVec2, DVec3};

use super::srgb_decode;
use crate::core::color::ColorMode;
use crate::core::material::MapRole;
use crate::core::texture::TextureImage;

/// An image's mip chain as colour, and as data where it differs (a specular or alpha map in
/// Srgb mode).
pub(super) struct ImageChains {
    colour: Vec<MipLevel>,
    data: Option<Vec<MipLevel>>,
}

impl ImageChains {
    /// `image`'s chains in `color` mode; `data` where a specular or alpha map reads it, which
    /// in Srgb mode reads its texels as data, undecoded.
    pub fn new(image: &TextureImage, color: ColorMode, data: bool) -> Self {
        Self {
            colour: MipLevel::chain(image, color),
            data: (color == ColorMode::Srgb && data)
                .then(|| MipLevel::chain(image, ColorMode::Direct)),
        }
    }

    /// The image as a map in `role` reads it at `uv`, `per_x` and `per_y` the change of `uv`
    /// one pixel right and one down.
    pub fn sample(&self, role: MapRole, uv: DVec2, per_x: DVec2, per_y: DVec2) -> DVec3 {
        trilinear(self.read_as(role), uv, per_x, per_y)
    }

    fn read_as(&self, role: MapRole) -> &[MipLevel] {
        match &self.data {
            Some(data) if !role.is_colour() => data,
            _ => &self.colour,
        }
    }
}

/// Trilinear filtering with repeat, as the GPU sampler: the level of detail from the
/// coordinates' change across a pixel (the larger of the two axes, in texels), then
/// bilinear samples of the two levels about it, blended.
fn trilinear(levels: &[MipLevel], uv: DVec2, per_x: DVec2, per_y: DVec2) -> DVec3 {
    let size = DVec2::new(f64::from(levels[0].width), f64::from(levels[0].height));
    let rho = (per_x * size).length().max((per_y * size).length());
    let lod = rho.log2().clamp(0.0, (levels.len() - 1) as f64);
    if !lod.is_finite() || lod == 0.0 {
        return levels[0].bilinear(uv);
    }
    let below = lod.floor() as usize;
    let above = (below + 1).min(levels.len() - 1);
    levels[below]
        .bilinear(uv)
        .lerp(levels[above].bilinear(uv), lod - lod.floor())
}

/// One level of a texture's mip chain, in linear f64 (sRGB texels decoded).
struct MipLevel {
    width: u32,
    height: u32,
    texels: Vec<DVec3>,
}

impl MipLevel {
    /// Level 0 and every half-size level down to 1x1, each texel the area-weighted mean of the
    /// texels above it covers (2x2, or up to 3 a side where a size is odd).
    fn chain(image: &TextureImage, color: ColorMode) -> Vec<MipLevel> {
        let decode = |v: u8| {
            let v = f64::from(v) / 255.0;
            match color {
                ColorMode::Direct => v,
                ColorMode::Srgb => srgb_decode(v),
            }
        };
        let mut chain = vec![MipLevel {
            width: image.width,
            height: image.height,
            texels: image
                .rgba
                .chunks_exact(4)
                .map(|t| DVec3::new(decode(t[0]), decode(t[1]), decode(t[2])))
                .collect(),
        }];
        while let Some(last) = chain.last().filter(|l| l.width > 1 || l.height > 1) {
            let (w, h) = ((last.width / 2).max(1), (last.height / 2).max(1));
            // The area of texel (x, y) below that texel (sx, sy) above covers, per axis: the
            // overlap of [sx, sx + 1) with [x, x + 1) scaled up to the level above.
            let overlap = |below: u32, above_size: u32, below_size: u32, source: u32| {
                let scale = f64::from(above_size) / f64::from(below_size);
                let (start, end) = (f64::from(below) * scale, f64::from(below + 1) * scale);
                (end.min(f64::from(source) + 1.0) - start.max(f64::from(source))).max(0.0) / scale
            };
            let texels = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let mut sum = DVec3::ZERO;
                    // At most three texels a side reach one below.
                    let reach = |below: u32, above_size: u32| {
                        (2 * below).saturating_sub(1)..(2 * below + 3).min(above_size)
                    };
                    for sy in reach(y, last.height) {
                        let wy = overlap(y, last.height, h, sy);
                        if wy == 0.0 {
                            continue;
                        }
                        for sx in reach(x, last.width) {
                            let wx = overlap(x, last.width, w, sx);
                            sum += last.texels[(sy * last.width + sx) as usize] * wx * wy;
                        }
                    }
                    sum
                })
                .collect();
            chain.push(MipLevel {
                width: w,
                height: h,
                texels,
            });
        }
        chain
    }

    /// Bilinear filtering with repeat.
    fn bilinear(&self, uv: DVec2) -> DVec3 {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let x = uv.x * w as f64 - 0.5;
        let y = uv.y * h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |tx: i64, ty: i64| {
            let (tx, ty) = (tx.rem_euclid(w), ty.rem_euclid(h));
            self.texels[(ty * w + tx) as usize]
        };
        // Wrapped while still f64: a huge coordinate saturates i64, and x0 + 1 would overflow.
        let (x0, y0) = (
            x0.rem_euclid(w as f64) as i64,
            y0.rem_euclid(h as f64) as i64,
        );
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Repeat wraps any coordinate, however large: the texel read is the one the coordinate's
    /// integer part wraps to (its fraction is gone at that size).
    #[test]
    fn bilinear_wraps_huge_coordinates_to_a_texel() {
        let texels: Vec<DVec3> = (0..6).map(|i| DVec3::splat(f64::from(i))).collect();
        let level = MipLevel {
            width: 3,
            height: 2,
            texels,
        };
        // In exact integers (Python's, on the same doubles): floor(3e38 · 3 − 0.5) mod 3 = 1 and
        // floor(−3e38 · 2 − 0.5) mod 2 = 0, so texel (1, 0).
        assert_eq!(level.bilinear(DVec2::new(3e38, -3e38)), DVec3::ONE);
        assert_eq!(level.bilinear(DVec2::new(0.5 / 3.0, 0.25)), DVec3::ZERO);
        assert_eq!(
            level.bilinear(DVec2::new(1.5 / 3.0, 1.5 / 2.0)),
            DVec3::splat(4.0)
        );
    }
}
