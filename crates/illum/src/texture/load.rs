//! Reading texture files: PNG, JPEG and TGA through the `image` crate (only those decoders
//! built), 8- or 16-bit, bounded by the [`Limits`] before and while decoding.

use super::{ColorSpace, Texture};
use crate::limits::{read_limited, Limits};
use crate::srgb::srgb_decode;
use glam::Vec4;
use std::collections::HashMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A texture file that could not be used: the file and what was wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TextureError {
    /// The file, as named.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// Decodes a texture file's bytes into linear values: sRGB-decoded RGB for
/// [`ColorSpace::Srgb`] (alpha stays linear), the values as they are for
/// [`ColorSpace::Linear`]. The size is checked from the header against
/// `limits.max_texture_pixels` before anything is inflated, and the decoder is given the same
/// bound, so a small file that would inflate to a huge image is refused.
///
/// ```
/// use illum::texture::{decode_texture, ColorSpace};
/// use illum::Limits;
/// // A 1 × 1 PNG of the byte 188: sRGB 188/255 is linear 0.5029.
/// let mut png = Vec::new();
/// {
///     let mut e = png::Encoder::new(&mut png, 1, 1);
///     e.set_color(png::ColorType::Grayscale);
///     e.write_header().unwrap().write_image_data(&[188]).unwrap();
/// }
/// let t = decode_texture(&png, "grey.png", ColorSpace::Srgb, &Limits::cli()).unwrap();
/// assert!((t.levels()[0].texel(0, 0).x - 0.5029).abs() < 1e-4);
/// let t = decode_texture(&png, "grey.png", ColorSpace::Linear, &Limits::cli()).unwrap();
/// assert_eq!(t.levels()[0].texel(0, 0).x, 188.0 / 255.0);
/// ```
pub fn decode_texture(
    bytes: &[u8],
    name: &str,
    space: ColorSpace,
    limits: &Limits,
) -> Result<Texture, TextureError> {
    let err = |message: String| TextureError {
        path: name.to_string(),
        message,
    };
    let reader = || {
        image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| err(e.to_string()))
    };
    let r = reader()?;
    match r.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg | image::ImageFormat::Tga) => {}
        Some(f) => {
            return Err(err(format!(
                "{f:?} images are not read; textures are PNG, JPEG or TGA"
            )))
        }
        None if name.to_ascii_lowercase().ends_with(".tga") => {}
        None => {
            return Err(err(
                "not a PNG, JPEG or TGA image (textures are one of those)".into(),
            ))
        }
    }
    let format = r.format().unwrap_or(image::ImageFormat::Tga);
    let mut r = image::ImageReader::with_format(Cursor::new(bytes), format);
    let (w, h) = image::ImageReader::with_format(Cursor::new(bytes), format)
        .into_dimensions()
        .map_err(|e| err(e.to_string()))?;
    let pixels = u64::from(w) * u64::from(h);
    if pixels == 0 {
        return Err(err("the image is empty (0 texels)".into()));
    }
    if pixels > limits.max_texture_pixels {
        return Err(err(format!(
            "{w} × {h} texels: expected at most {} texels {}",
            limits.max_texture_pixels,
            limits.which()
        )));
    }
    let mut l = image::Limits::default();
    l.max_image_width = Some(w);
    l.max_image_height = Some(h);
    // The decoded image at 16 bits per channel, RGBA, and the decoder's own buffers.
    l.max_alloc = Some(pixels * 8 + (64 << 20));
    r.limits(l);
    let image = r.decode().map_err(|e| err(e.to_string()))?;
    let has_alpha = image.color().has_alpha();
    let rgba = image.to_rgba32f();
    let decode = |c: f32| match space {
        ColorSpace::Srgb => srgb_decode(c),
        ColorSpace::Linear => c,
    };
    let texels = rgba
        .pixels()
        .map(|p| Vec4::new(decode(p[0]), decode(p[1]), decode(p[2]), p[3]))
        .collect();
    Ok(Texture::from_linear(w, h, texels, has_alpha, name))
}

/// Textures read so far, by file and colour space: a file two materials name is read, decoded
/// and mip-mapped once, and both share it.
#[derive(Debug, Default)]
pub struct TextureCache {
    textures: HashMap<(PathBuf, ColorSpace), Arc<Texture>>,
}

impl TextureCache {
    /// The texture at `path` (shown as `name` in messages), read through `limits`.
    ///
    /// # Errors
    /// When the file cannot be read, is too large or is not a readable PNG, JPEG or TGA.
    pub fn load(
        &mut self,
        path: &Path,
        name: &str,
        space: ColorSpace,
        limits: &Limits,
    ) -> Result<Arc<Texture>, TextureError> {
        let key = (
            path.canonicalize().unwrap_or_else(|_| path.to_path_buf()),
            space,
        );
        if let Some(t) = self.textures.get(&key) {
            return Ok(t.clone());
        }
        let bytes =
            read_limited(path, limits.max_texture_bytes, "texture", limits).map_err(|e| {
                TextureError {
                    path: name.to_string(),
                    message: e.to_string(),
                }
            })?;
        let t = Arc::new(decode_texture(&bytes, name, space, limits)?);
        self.textures.insert(key, t.clone());
        Ok(t)
    }

    /// The number of distinct textures read.
    #[must_use]
    pub fn len(&self) -> usize {
        self.textures.len()
    }

    /// Whether none was read.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.textures.is_empty()
    }
}
