//! Diffuse texture images, decoded to RGBA8 by `image`.

use std::path::Path;

use crate::error::InputError;

/// Decoded pixels, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureImage {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// Decodes an encoded image (PNG, JPEG); `path` names it in errors.
pub fn decode_texture(bytes: &[u8], path: &Path) -> Result<TextureImage, InputError> {
    let image = image::load_from_memory(bytes)
        .map_err(|e| InputError::new(path, format!("cannot decode texture: {e}")))?
        .into_rgba8();
    Ok(TextureImage {
        width: image.width(),
        height: image.height(),
        rgba: image.into_raw(),
    })
}
