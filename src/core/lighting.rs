//! What the lighting model is, shared by the scene format that names it, the World that holds
//! it and the renderer that draws it: the shape of the highlight and how many lights there are
//! room for.

use serde::Deserialize;

/// The most lights a scene may hold; the shader's light array has this many slots.
pub const MAX_LIGHTS: usize = 16;

/// How the specular highlight is worked.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
pub enum Shading {
    /// pow(max(R·V, 0), shininess), R the light reflected about the normal: the original
    /// program's model.
    #[default]
    Phong,
    /// pow(max(N·H, 0), shininess), H halfway between the light and the eye: Blinn's, which
    /// keeps a highlight at grazing angles. The same exponent gives a broader highlight.
    BlinnPhong,
}
