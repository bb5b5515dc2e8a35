//! How lit values become pixels.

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
