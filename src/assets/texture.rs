//! Diffuse texture images, decoded to RGBA8 by `image`.

use std::path::Path;

use super::source;
use crate::error::InputError;

/// Decoded pixels, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

pub fn load_texture(path: &Path) -> Result<TextureImage, InputError> {
    let bytes = source::read_bytes(path)
        .map_err(|e| InputError::new(path, format!("cannot read texture: {e}")))?;
    let image = image::load_from_memory(&bytes)
        .map_err(|e| InputError::new(path, format!("cannot decode texture: {e}")))?
        .into_rgba8();
    Ok(TextureImage {
        width: image.width(),
        height: image.height(),
        rgba: image.into_raw(),
    })
}
