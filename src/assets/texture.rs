//! Diffuse texture images, decoded to RGBA8 by `image`.

use std::path::Path;

use crate::core::error::InputError;
use crate::core::texture::TextureImage;

/// The largest texture side every WebGPU adapter accepts (`max_texture_dimension_2d`).
pub const MAX_SIDE: u32 = 8192;

/// Decodes an encoded image (PNG, JPEG); `path` names it in errors.
pub fn decode_texture(bytes: &[u8], path: &Path) -> Result<TextureImage, InputError> {
    let image = image::load_from_memory(bytes)
        .map_err(|e| InputError::new(path, format!("cannot decode texture: {e}")))?
        .into_rgba8();
    let (width, height) = image.dimensions();
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(InputError::new(
            path,
            format!(
                "texture is {width}x{height}: each side must be 1..={MAX_SIDE} pixels (the WebGPU limit every adapter meets)"
            ),
        ));
    }
    Ok(TextureImage {
        width: image.width(),
        height: image.height(),
        rgba: image.into_raw(),
    })
}
