//! Animated PNG (APNG): the frames of a sweep in one file that browsers play.

use super::png::configure;
use super::{Compression, Film, PngError};
use crate::scene::Encoding;
use std::io::Write;

/// Writes the frames of an animation one at a time, so only the compressed file stays in
/// memory. Every frame is a full image of the same size; the first is also the still image
/// that viewers without APNG support show. It loops forever.
///
/// ```
/// use illum::film::{ApngWriter, Compression, Film};
/// use illum::Encoding;
/// let mut bytes = Vec::new();
/// let mut w = ApngWriter::new(&mut bytes, 4, 2, 3, 10, Encoding::Linear, Compression::Fast).unwrap();
/// for _ in 0..3 {
///     w.write_frame(&Film::new(4, 2)).unwrap();
/// }
/// w.finish().unwrap();
/// assert_eq!(&bytes[1..4], b"PNG");
/// ```
pub struct ApngWriter<W: Write> {
    writer: ::png::Writer<W>,
    width: u32,
    height: u32,
    encoding: Encoding,
}

impl<W: Write> ApngWriter<W> {
    /// Start an animation of `frames` frames of `width × height`, shown at `fps` frames per
    /// second, encoded as [`super::encode_png`] encodes a still.
    ///
    /// # Errors
    /// If `frames` or `fps` is 0, or writing the header fails.
    pub fn new(
        out: W,
        width: u32,
        height: u32,
        frames: u32,
        fps: u16,
        encoding: Encoding,
        compression: Compression,
    ) -> Result<ApngWriter<W>, PngError> {
        let mut enc = ::png::Encoder::new(out, width, height);
        configure(&mut enc, encoding, compression);
        enc.set_animated(frames, 0)?;
        enc.set_frame_delay(1, fps)?;
        let writer = enc.write_header()?;
        Ok(ApngWriter {
            writer,
            width,
            height,
            encoding,
        })
    }

    /// Add the next frame.
    ///
    /// # Errors
    /// If the film's size is not the animation's, or more frames are written than announced.
    pub fn write_frame(&mut self, film: &Film) -> Result<(), PngError> {
        if (film.width, film.height) != (self.width, self.height) {
            return Err(PngError::from(::png::EncodingError::IoError(
                std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!(
                        "a {}×{} frame in a {}×{} animation",
                        film.width, film.height, self.width, self.height
                    ),
                ),
            )));
        }
        self.writer.write_image_data(&film.to_rgb8(self.encoding))?;
        Ok(())
    }

    /// Finish the file.
    ///
    /// # Errors
    /// If fewer frames were written than announced, or writing fails.
    pub fn finish(self) -> Result<(), PngError> {
        self.writer.finish()?;
        Ok(())
    }
}
