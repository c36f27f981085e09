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
    let row = width as usize * 3;
    if compression == Compression::Fast && data.len() == row * height as usize && row > 0 {
        let mut rows = FastRows::new(width, height, encoding);
        rows.push(&[], data)?;
        return rows.finish(data);
    }
    // Other levels, and the wrong amount of data (which `png` reports).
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

/// The fast PNG encoding fed a band of rows at a time, so that a renderer which finishes its
/// rows in order can compress them while it renders the next ones: each row `Up`-filtered and
/// deflated with `fdeflate`, as `png`'s encoder does for its fast level (which
/// [`Compression::Fast`] selects), down to its fall-back to stored blocks when deflate would
/// not make the data smaller. [`FastRows::finish`] returns the bytes of
/// `encode_rgb8(width, height, data, encoding, Compression::Fast)`; a test holds the two to
/// `png`'s own encoder.
pub(crate) struct FastRows {
    width: u32,
    height: u32,
    encoding: Encoding,
    /// The filter-type byte and one filtered row.
    line: Vec<u8>,
    deflate: fdeflate::Compressor<Vec<u8>>,
    rows: u32,
}

impl FastRows {
    /// An encoder for a `width × height` RGB image (`width > 0`).
    pub(crate) fn new(width: u32, height: u32, encoding: Encoding) -> FastRows {
        let row = width as usize * 3;
        let mut line = vec![0; row + 1];
        line[0] = ::png::FilterType::Up as u8;
        FastRows {
            width,
            height,
            encoding,
            line,
            // Writing the zlib header to a Vec cannot fail.
            deflate: fdeflate::Compressor::new(Vec::with_capacity(row * height as usize / 4))
                .expect("writing to memory"),
            rows: 0,
        }
    }

    /// Compress the next rows, `rows` (whole rows of `3 × width` bytes); `above` is the row
    /// before them, empty for the first rows of the image (the `Up` filter takes the row above
    /// the image as zeros).
    ///
    /// # Errors
    /// If `rows` is not whole rows, or goes past the image's height.
    pub(crate) fn push<'a>(&mut self, mut above: &'a [u8], rows: &'a [u8]) -> Result<(), PngError> {
        let row = self.line.len() - 1;
        let count = rows.len() / row;
        if rows.len() % row != 0
            || self.rows as usize + count > self.height as usize
            || (above.len() != row && !(above.is_empty() && self.rows == 0))
        {
            return Err(wrong_size(row * self.height as usize, rows.len()));
        }
        for line in rows.chunks_exact(row) {
            let out = &mut self.line[1..];
            if above.is_empty() {
                out.copy_from_slice(line);
            } else {
                for ((o, &b), &a) in out.iter_mut().zip(line).zip(above) {
                    *o = b.wrapping_sub(a);
                }
            }
            self.deflate
                .write_data(&self.line)
                .expect("writing to memory");
            above = line;
        }
        self.rows += count as u32;
        Ok(())
    }

    /// The PNG file, once every row has been pushed; `data` is the whole image again, for the
    /// stored fall-back.
    ///
    /// # Errors
    /// If rows are missing or `data` is not the image's size.
    pub(crate) fn finish(self, data: &[u8]) -> Result<Vec<u8>, PngError> {
        let row = self.line.len() - 1;
        let size = row * self.height as usize;
        if self.rows != self.height || data.len() != size {
            return Err(wrong_size(size, data.len()));
        }
        let mut zlib = self.deflate.finish().expect("writing to memory");
        if zlib.len()
            > fdeflate::StoredOnlyCompressor::<()>::compressed_size(
                (row + 1) * self.height as usize,
            )
        {
            // As `png` does: deflate did not pay, so store the rows unfiltered.
            let mut stored = fdeflate::StoredOnlyCompressor::new(std::io::Cursor::new(Vec::new()))
                .expect("writing to memory");
            for line in data.chunks_exact(row) {
                stored.write_data(&[0]).expect("writing to memory");
                stored.write_data(line).expect("writing to memory");
            }
            zlib = stored.finish().expect("writing to memory").into_inner();
        }
        let mut out = Vec::with_capacity(zlib.len() + 128);
        {
            let mut enc = ::png::Encoder::new(&mut out, self.width, self.height);
            configure(&mut enc, self.encoding, Compression::Fast);
            let mut w = enc.write_header()?;
            for chunk in zlib.chunks(i32::MAX as usize) {
                w.write_chunk(::png::chunk::IDAT, chunk)?;
            }
            w.finish()?;
        }
        Ok(out)
    }
}

/// `png`'s error for image data of the wrong size.
fn wrong_size(expected: usize, actual: usize) -> PngError {
    PngError(::png::EncodingError::IoError(std::io::Error::new(
        std::io::ErrorKind::InvalidInput,
        format!("expected {expected} bytes of image data, got {actual}"),
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `png`'s own encoder at the fast level with the `Up` filter: what `encode_rgb8` wrote
    /// before it had `FastRows`, and what `FastRows` must write.
    fn png_reference(width: u32, height: u32, data: &[u8], encoding: Encoding) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = ::png::Encoder::new(&mut out, width, height);
            configure(&mut enc, encoding, Compression::Fast);
            let mut w = enc.write_header().unwrap();
            w.write_image_data(data).unwrap();
            w.finish().unwrap();
        }
        out
    }

    /// `FastRows` fed in bands of `band` rows.
    fn in_bands(width: u32, height: u32, data: &[u8], encoding: Encoding, band: usize) -> Vec<u8> {
        let row = width as usize * 3;
        let mut rows = FastRows::new(width, height, encoding);
        let mut above: &[u8] = &[];
        for chunk in data.chunks(row * band) {
            rows.push(above, chunk).unwrap();
            above = &chunk[chunk.len() - row..];
        }
        rows.finish(data).unwrap()
    }

    /// A deterministic byte stream (a 64-bit LCG's high bytes).
    fn noise(n: usize, seed: u64) -> Vec<u8> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (x >> 56) as u8
            })
            .collect()
    }

    #[test]
    fn fast_rows_write_the_bytes_of_pngs_fast_encoder() {
        let grid = {
            let mut scene = crate::Scene::phong_grid();
            scene.image.width = 160;
            scene.image.height = 90;
            crate::render(&scene).to_rgb8(Encoding::Linear)
        };
        let gradient: Vec<u8> = (0..37 * 23 * 3).map(|i| (i % 251) as u8).collect();
        let cases: Vec<(u32, u32, Vec<u8>)> = vec![
            (160, 90, grid),
            (37, 23, gradient),
            // Noise does not deflate: `png` falls back to stored blocks, and so must we.
            (64, 48, noise(64 * 48 * 3, 7)),
            (1, 1, vec![200, 100, 50]),
            (5, 1, noise(15, 3)),
            (1, 9, noise(27, 4)),
        ];
        for (w, h, data) in &cases {
            for encoding in [Encoding::Linear, Encoding::Srgb] {
                let expected = png_reference(*w, *h, data, encoding);
                assert_eq!(
                    encode_rgb8(*w, *h, data, encoding, Compression::Fast).unwrap(),
                    expected,
                    "{w}×{h} {encoding:?}"
                );
                for band in [1, 2, 16, *h as usize] {
                    assert_eq!(
                        in_bands(*w, *h, data, encoding, band),
                        expected,
                        "{w}×{h} {encoding:?} in bands of {band}"
                    );
                }
            }
        }
        // The noise case did take the stored path (its file is larger than its pixels).
        let stored = png_reference(64, 48, &cases[2].2, Encoding::Linear);
        assert!(stored.len() > 64 * 48 * 3, "{}", stored.len());
    }

    #[test]
    fn fast_rows_refuse_wrong_sizes() {
        let mut rows = FastRows::new(2, 2, Encoding::Linear);
        // Not whole rows.
        assert!(rows.push(&[], &[1, 2, 3, 4]).is_err());
        rows.push(&[], &[1; 6]).unwrap();
        // A second band needs the row above it.
        assert!(rows.push(&[], &[1; 6]).is_err());
        // Past the last row.
        assert!(rows.push(&[1; 6], &[1; 12]).is_err());
        // Finished with a row missing.
        assert!(FastRows::new(2, 2, Encoding::Linear)
            .finish(&[0; 12])
            .is_err());
        // The wrong amount of data to encode_rgb8 is still an error, not a panic.
        assert!(encode_rgb8(2, 2, &[0; 11], Encoding::Linear, Compression::Fast).is_err());
    }
}
