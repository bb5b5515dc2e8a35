//! How lit values become pixels.

use glam::Vec3;
use serde::Deserialize;

/// The colour pipeline of a scene.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum ColorMode {
    /// The original program's look: lit values written straight to an 8-bit target, textures
    /// used as stored, no gamma anywhere.
    #[default]
    Direct,
    /// Lighting in linear light: textures decoded from sRGB, the output encoded to sRGB.
    Srgb,
}

impl ColorMode {
    /// A colour as a scene, an MTL file or a preset writes it, as the linear value lighting
    /// works in. `Srgb` reads it as sRGB-encoded, as colour pickers, three.js and Blender do, so
    /// a preset keeps its hue and an unlit colour shows as written; `Direct` takes it as it is,
    /// as the original program did.
    pub fn linear(self, written: Vec3) -> Vec3 {
        match self {
            Self::Direct => written,
            Self::Srgb => written.map(|c| srgb_to_linear(f64::from(c)) as f32),
        }
    }
}

/// The sRGB transfer function's inverse (IEC 61966-2-1), for one channel. Values past 1 (an
/// intensity above white) follow the curve on; negative ones, which validation refuses, stay.
pub fn srgb_to_linear(encoded: f64) -> f64 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB transfer function (IEC 61966-2-1): linear light to the value stored.
pub fn linear_to_srgb(linear: f64) -> f64 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}
