//! PNG encoding.

use super::Film;
use crate::scene::Encoding;

/// How hard the PNG encoder compresses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Compression {
    /// Fast deflate (the default): about a tenth of the time of zlib's default level for files
    /// somewhat larger.
    #[default]
    Fast,
    /// zlib's default level.
    Default,
    /// The smallest files, slowest.
    Best,
}

/// PNG encoding failed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("PNG encoding failed: {0}")]
pub struct PngError(#[from] ::png::EncodingError);

/// Encode the film as an 8-bit RGB PNG. `Linear` writes no colour-space chunk (the bytes are
/// the clamped linear values); `Srgb` applies the sRGB transfer function and writes an sRGB chunk.
///
/// # Errors
/// Only if the encoder fails, which for in-memory output means a bug.
pub fn encode_png(
    film: &Film,
    encoding: Encoding,
    compression: Compression,
) -> Result<Vec<u8>, PngError> {
    encode_rgb8(
        film.width,
        film.height,
        &film.to_rgb8(encoding),
        encoding,
        compression,
    )
}

/// Encode 8-bit RGB bytes (row-major, `width × height × 3`, already encoded with `encoding`)
/// exactly as [`encode_png`] encodes a film: `encode_png(f, e, c)` is
/// `encode_rgb8(f.width, f.height, &f.to_rgb8(e), e, c)`. `illum merge` uses it so that a
/// merged image has the bytes of the full render.
///
/// # Errors
/// If `data` is not `width × height × 3` bytes, or the encoder fails.
pub fn encode_rgb8(
    width: u32,
    height: u32,
    data: &[u8],
    encoding: Encoding,
    compression: Compression,
) -> Result<Vec<u8>, PngError> {
    let mut out = Vec::with_capacity(data.len() / 2 + 1024);
    {
        let mut enc = ::png::Encoder::new(&mut out, width, height);
        configure(&mut enc, encoding, compression);
        let mut w = enc.write_header()?;
        w.write_image_data(data)?;
        w.finish()?;
    }
    Ok(out)
}

/// The encoder settings every PNG of ours uses: 8-bit RGB, the compression's deflate level and
/// filter, and an sRGB chunk for `Srgb`.
pub(crate) fn configure<W: std::io::Write>(
    enc: &mut ::png::Encoder<'_, W>,
    encoding: Encoding,
    compression: Compression,
) {
    enc.set_color(::png::ColorType::Rgb);
    enc.set_depth(::png::BitDepth::Eight);
    match compression {
        Compression::Fast => {
            enc.set_compression(::png::Compression::Fast);
            enc.set_filter(::png::FilterType::Up);
        }
        Compression::Default => enc.set_compression(::png::Compression::Default),
        Compression::Best => {
            enc.set_compression(::png::Compression::Best);
            enc.set_adaptive_filter(::png::AdaptiveFilterType::Adaptive);
        }
    }
    if encoding == Encoding::Srgb {
        enc.set_source_srgb(::png::SrgbRenderingIntent::Perceptual);
    }
}
