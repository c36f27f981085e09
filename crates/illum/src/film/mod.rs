//! The film: a linear floating-point image, and its encodings.

mod apng;
mod atomic;
mod exr;
mod merge;
mod png;
mod stale;

pub use apng::ApngWriter;
pub use atomic::write_atomically;
pub use exr::encode_exr;
pub use merge::{
    fnv1a64, merge_files, merge_parts, read_part, sidecar_path, MergeError, Part, PartInfo,
    SIDECAR_FORMAT,
};
pub use png::{encode_png, encode_rgb8, Compression, PngError};

use crate::scene::Encoding;
use glam::Vec3A;

/// A linear RGB image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` colours, row-major.
    pub pixels: Vec<Vec3A>,
}

impl Film {
    /// A black film.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: vec![Vec3A::ZERO; width as usize * height as usize],
        }
    }

    /// The colour at column `x`, row `y`.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> Vec3A {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// The 8-bit RGB bytes of the image, row-major.
    #[must_use]
    pub fn to_rgb8(&self, encoding: Encoding) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for c in p.to_array() {
                out.push(encode_channel(c, encoding));
            }
        }
        out
    }
}

/// One channel to a byte: `round(255 · clamp(I, 0, 1))`, half away from zero, after the sRGB
/// transfer function when asked. NaN becomes 0.
///
/// ```
/// use illum::film::encode_channel;
/// use illum::Encoding;
/// assert_eq!(encode_channel(0.5, Encoding::Linear), 128);  // 127.5 rounds up
/// assert_eq!(encode_channel(1.7, Encoding::Linear), 255);
/// assert_eq!(encode_channel(-0.2, Encoding::Linear), 0);
/// assert_eq!(encode_channel(0.5, Encoding::Srgb), 188);    // 1.055·0.5^(1/2.4) − 0.055 = 0.7354
/// ```
#[must_use]
#[inline]
pub fn encode_channel(i: f32, encoding: Encoding) -> u8 {
    let c = if i.is_nan() { 0.0 } else { i.clamp(0.0, 1.0) };
    let c = match encoding {
        Encoding::Linear => c,
        Encoding::Srgb => {
            if c <= 0.003_130_8 {
                12.92 * c
            } else {
                1.055 * c.powf(1.0 / 2.4) - 0.055
            }
        }
    };
    (255.0 * c).round() as u8
}
