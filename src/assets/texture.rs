//! Texture images (diffuse, specular and emission maps), decoded to RGBA8 by `image` under the
//! device's limits: the size is read from the image's header and refused before any pixel is
//! decoded.

use std::io::Cursor;
use std::path::Path;

use super::Limits;
use crate::core::error::InputError;
use crate::core::texture::TextureImage;

/// Why an image was not taken.
#[derive(Clone, Debug, PartialEq)]
pub enum TextureRefusal {
    /// Larger than the graphics device takes: the scene cannot be drawn as it is.
    TooLarge(InputError),
    /// Not there, or not an image phong reads: the parts using it are drawn without it, as
    /// peers draw a model whose texture is missing.
    Unreadable(InputError),
}

impl TextureRefusal {
    /// What is wrong, naming the image.
    pub fn error(&self) -> &InputError {
        match self {
            Self::TooLarge(e) | Self::Unreadable(e) => e,
        }
    }
}

/// Decodes an encoded image (PNG, JPEG, GIF, BMP, TGA, TIFF, WebP, Radiance HDR, whose values are
/// clamped to 0–1); `path` names it in errors.
pub fn decode_texture(
    bytes: &[u8],
    path: &Path,
    limits: &Limits,
) -> Result<TextureImage, TextureRefusal> {
    let error = |message: String| TextureRefusal::Unreadable(InputError::new(path, message));
    let side = limits.max_texture_side;
    let reader = || {
        let mut reader = image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| error(format!("cannot read texture: {e}")))?;
        // A TGA has no signature to know it by: its extension says.
        if reader.format().is_none()
            && let Ok(format) = image::ImageFormat::from_path(path)
        {
            reader.set_format(format);
        }
        Ok(reader)
    };
    let (width, height) = reader()?
        .into_dimensions()
        .map_err(|e| error(format!("cannot decode texture: {e}")))?;
    if width == 0 || height == 0 || width > side || height > side {
        return Err(TextureRefusal::TooLarge(InputError::new(
            path,
            format!(
                "texture is {width}x{height}: each side must be 1..={side} pixels, the most the graphics device takes"
            ),
        )));
    }
    let mut decode_limits = image::Limits::default();
    decode_limits.max_image_width = Some(side);
    decode_limits.max_image_height = Some(side);
    // The decoded image and its RGBA copy, with room for a decoder's own buffers.
    decode_limits.max_alloc = Some(u64::from(width) * u64::from(height) * 16 + (64 << 20));
    let mut reader = reader()?;
    reader.limits(decode_limits);
    let image = reader
        .decode()
        .map_err(|e| error(format!("cannot decode texture: {e}")))?
        .into_rgba8();
    Ok(TextureImage::new(
        image.width(),
        image.height(),
        image.into_raw(),
    ))
}
