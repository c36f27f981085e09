//! Reading texture files: PNG, JPEG and TGA through the `image` crate (only those decoders
//! built), 8- or 16-bit, bounded by the [`Limits`] before and while decoding.

use super::{ColorSpace, Texture};
use crate::limits::{read_limited, Limits};
use crate::srgb::srgb_decode;
use glam::Vec4;
use rayon::prelude::*;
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
    // Every channel value of the file becomes its linear value through a table of all the
    // values its depth has (256, or 65536 for 16 bits): the same numbers as the curve applied
    // to each texel (`srgb_decode(v / max)`), computed once per value, not once per texel.
    let table = |max: u32| -> Vec<f32> {
        (0..=max)
            .map(|v| {
                let c = v as f32 / max as f32;
                match space {
                    ColorSpace::Srgb => srgb_decode(c),
                    ColorSpace::Linear => c,
                }
            })
            .collect()
    };
    let texels = if image.color().bytes_per_pixel() / image.color().channel_count() > 1 {
        linear_texels(image.to_rgba16().as_raw(), &table(65535))
    } else {
        linear_texels(image.to_rgba8().as_raw(), &table(255))
    };
    Ok(Texture::from_linear(w, h, texels, has_alpha, name))
}

/// RGBA channel values (8- or 16-bit) as linear texels: RGB through `table` (indexed by the
/// value), alpha value/max.
fn linear_texels<T: Copy + Into<usize> + Sync>(raw: &[T], table: &[f32]) -> Vec<Vec4> {
    let max = (table.len() - 1) as f32;
    raw.par_chunks(4)
        .map(|p| {
            let [r, g, b, a] = [p[0], p[1], p[2], p[3]].map(Into::into);
            Vec4::new(table[r], table[g], table[b], a as f32 / max)
        })
        .collect()
}

/// Textures read so far, by file and colour space: a file two materials name is read, decoded
/// and mip-mapped once, and both share it.
#[derive(Clone, Debug, Default)]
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

    /// Keep only the textures `keep` says to (by the texture).
    pub fn retain(&mut self, mut keep: impl FnMut(&Texture) -> bool) {
        self.textures.retain(|_, t| keep(t));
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
