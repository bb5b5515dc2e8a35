//! Texture images (the maps of every role), decoded to RGBA8 by `image` under the device's
//! limits: the size is read from the image's header and refused before any pixel is decoded.
//! Then made into what the map reads, where that is not the image as written (a coverage
//! mask, a normal map from heights).

use std::io::Cursor;
use std::path::Path;

use super::Limits;
use crate::core::error::InputError;
use crate::core::material::MapRole;
use crate::core::texture::TextureImage;

/// How a map reads its image file; images are cached by file and use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(super) enum ImageUse {
    AsWritten,
    /// An alpha map (`map_d`): see [`TextureImage::coverage_mask`].
    CoverageMask,
    /// A bump map: its heights, times the scale (held by its bits), made a normal map (see
    /// [`TextureImage::normals_from_heights`]).
    HeightsToNormals(u32),
}

impl ImageUse {
    /// What a map of `role` reads; `height_scale` is its material's (see `Material`).
    pub fn of(role: MapRole, height_scale: Option<f32>) -> Self {
        match (role, height_scale) {
            (MapRole::Alpha, _) => Self::CoverageMask,
            (MapRole::Normal, Some(scale)) => Self::HeightsToNormals(scale.to_bits()),
            _ => Self::AsWritten,
        }
    }

    pub fn apply(self, image: TextureImage) -> TextureImage {
        match self {
            Self::AsWritten => image,
            Self::CoverageMask => image.coverage_mask(),
            Self::HeightsToNormals(scale) => image.normals_from_heights(f32::from_bits(scale)),
        }
    }
}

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
