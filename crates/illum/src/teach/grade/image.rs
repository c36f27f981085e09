//! Reading a student's image: PNG (any bit depth and colour type, through the `png` crate) or
//! the PPM that student ray tracers write (`P3` text or `P6` binary, read here: it is a dozen
//! lines, and no maintained crate reads PPM without pulling in every image format).
//!
//! Both are bounded before anything large is allocated: the image must have the size the
//! grader expects, which the header says, so a small file that claims a huge image (a
//! decompression bomb) is refused from its header.

use std::io::Read;
use std::path::Path;

/// A student's image: 8-bit RGB, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StudentImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` pixels, row by row.
    pub pixels: Vec<[u8; 3]>,
}

/// Why a student's image could not be read.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ImageError {
    /// The file could not be opened or read.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: String,
        /// The error.
        cause: std::io::Error,
    },
    /// Neither a PNG nor a PPM.
    #[error("{path}: not a PNG or PPM (P3, P6) image: it starts with {start:?}")]
    Format {
        /// The file.
        path: String,
        /// Its first bytes.
        start: String,
    },
    /// The PNG decoder refused it.
    #[error("{path}: {cause}")]
    Png {
        /// The file.
        path: String,
        /// The decoder's error.
        cause: png::DecodingError,
    },
    /// A PPM's header or data is malformed, at `line`:`column` (1-based).
    #[error("{path}:{line}:{column}: {message}")]
    Ppm {
        /// The file.
        path: String,
        /// The line.
        line: usize,
        /// The column.
        column: usize,
        /// What was expected.
        message: String,
    },
    /// The image is not the scene's size.
    #[error(
        "{path} is {width}×{height} pixels, but the scene renders {expected_width}×{expected_height}: \
         render the student's image at the scene's size (or change the scene's with --set \
         image.width=… --set image.height=…)"
    )]
    Size {
        /// The file.
        path: String,
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
        /// The scene's width.
        expected_width: u32,
        /// The scene's height.
        expected_height: u32,
    },
}

impl StudentImage {
    /// Read `path`, which must be `width × height` pixels; at most `max_bytes` of it are read.
    ///
    /// # Errors
    /// [`ImageError`]: unreadable, not PNG or PPM, malformed, or of the wrong size.
    pub fn read(
        path: &Path,
        width: u32,
        height: u32,
        max_bytes: u64,
    ) -> Result<StudentImage, ImageError> {
        let name = path.display().to_string();
        let io = |cause| ImageError::Io {
            path: name.clone(),
            cause,
        };
        let file = crate::limits::open_regular(path).map_err(io)?;
        let mut bytes = Vec::new();
        file.take(max_bytes + 1)
            .read_to_end(&mut bytes)
            .map_err(io)?;
        if bytes.len() as u64 > max_bytes {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::FileTooLarge,
                format!("larger than {max_bytes} bytes"),
            )));
        }
        StudentImage::decode(&name, &bytes, width, height)
    }

    /// Decode `bytes` (a PNG or PPM file's contents, named `name` in errors), which must be
    /// `width × height` pixels.
    ///
    /// ```
    /// use illum::teach::grade::StudentImage;
    /// let ppm = b"P3\n# two pixels\n2 1\n255\n255 0 0  0 0 255\n";
    /// let image = StudentImage::decode("a.ppm", ppm, 2, 1).unwrap();
    /// assert_eq!(image.pixels, vec![[255, 0, 0], [0, 0, 255]]);
    /// let wrong = StudentImage::decode("a.ppm", ppm, 4, 4).unwrap_err().to_string();
    /// assert!(wrong.contains("is 2×1 pixels, but the scene renders 4×4"));
    /// ```
    ///
    /// # Errors
    /// As [`StudentImage::read`].
    pub fn decode(
        name: &str,
        bytes: &[u8],
        width: u32,
        height: u32,
    ) -> Result<StudentImage, ImageError> {
        let size = |w: u32, h: u32| {
            if (w, h) == (width, height) {
                Ok(())
            } else {
                Err(ImageError::Size {
                    path: name.to_owned(),
                    width: w,
                    height: h,
                    expected_width: width,
                    expected_height: height,
                })
            }
        };
        if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            decode_png(name, bytes, size)
        } else if bytes.starts_with(b"P3") || bytes.starts_with(b"P6") {
            decode_ppm(name, bytes, size)
        } else {
            Err(ImageError::Format {
                path: name.to_owned(),
                start: String::from_utf8_lossy(&bytes[..bytes.len().min(8)]).into_owned(),
            })
        }
    }
}

fn decode_png(
    name: &str,
    bytes: &[u8],
    size: impl Fn(u32, u32) -> Result<(), ImageError>,
) -> Result<StudentImage, ImageError> {
    let err = |cause| ImageError::Png {
        path: name.to_owned(),
        cause,
    };
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    // Palette and low depths expanded, 16 bits cut to 8: every PNG becomes 8-bit samples.
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(err)?;
    let (w, h) = {
        let info = reader.info();
        (info.width, info.height)
    };
    // From the header alone, before the image is allocated or inflated.
    size(w, h)?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).map_err(err)?;
    let data = &buf[..frame.buffer_size()];
    let channels = frame.color_type.samples();
    let pixels = data
        .chunks_exact(channels)
        .map(|p| match channels {
            1 | 2 => [p[0]; 3],
            _ => [p[0], p[1], p[2]],
        })
        .collect();
    Ok(StudentImage {
        width: w,
        height: h,
        pixels,
    })
}

/// A cursor over a PPM that knows its line and column.
struct Ppm<'a> {
    name: &'a str,
    bytes: &'a [u8],
    at: usize,
}

impl Ppm<'_> {
    fn error(&self, at: usize, message: impl Into<String>) -> ImageError {
        let before = &self.bytes[..at.min(self.bytes.len())];
        let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
        let column = at
            - before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1)
            + 1;
        ImageError::Ppm {
            path: self.name.to_owned(),
            line,
            column,
            message: message.into(),
        }
    }

    /// Skip whitespace and `#` comments.
    fn skip(&mut self) {
        while let Some(&b) = self.bytes.get(self.at) {
            if b == b'#' {
                while self.bytes.get(self.at).is_some_and(|&b| b != b'\n') {
                    self.at += 1;
                }
            } else if b.is_ascii_whitespace() {
                self.at += 1;
            } else {
                break;
            }
        }
    }

    /// The next decimal number, at most `max`; `what` names it in errors.
    fn number(&mut self, what: &str, max: u32) -> Result<u32, ImageError> {
        self.skip();
        let start = self.at;
        let mut value: u64 = 0;
        while let Some(&b) = self.bytes.get(self.at).filter(|b| b.is_ascii_digit()) {
            value = (value * 10 + u64::from(b - b'0')).min(u64::from(u32::MAX) + 1);
            self.at += 1;
        }
        if self.at == start {
            let found = match self.bytes.get(start) {
                None => "the end of the file".to_owned(),
                Some(b) => format!("{:?}", char::from(*b)),
            };
            return Err(self.error(start, format!("expected {what}, found {found}")));
        }
        if value > u64::from(max) {
            return Err(self.error(start, format!("{what} is {value}: at most {max}")));
        }
        Ok(value as u32)
    }
}

fn decode_ppm(
    name: &str,
    bytes: &[u8],
    size: impl Fn(u32, u32) -> Result<(), ImageError>,
) -> Result<StudentImage, ImageError> {
    let binary = bytes[1] == b'6';
    let mut p = Ppm { name, bytes, at: 2 };
    let w = p.number("the width", u32::MAX)?;
    let h = p.number("the height", u32::MAX)?;
    size(w, h)?;
    let max = p.number("the maximum value (1 to 65535)", 65535)?;
    if max == 0 {
        return Err(p.error(p.at - 1, "the maximum value is 0: expected 1 to 65535"));
    }
    let scale = |v: u32| ((v * 255 + max / 2) / max) as u8;
    let count = w as usize * h as usize * 3;
    let mut samples = Vec::with_capacity(count);
    if binary {
        // One whitespace byte, then the raster.
        let start = p.at + 1;
        let wide = max > 255;
        let need = count * if wide { 2 } else { 1 };
        let data = bytes.get(start..start + need).ok_or_else(|| {
            p.error(
                bytes.len(),
                format!(
                    "the raster ends after {} of its {need} bytes",
                    bytes.len().saturating_sub(start)
                ),
            )
        })?;
        if wide {
            samples.extend(
                data.chunks_exact(2)
                    .map(|b| scale(u32::from(u16::from_be_bytes([b[0], b[1]])).min(max))),
            );
        } else {
            samples.extend(data.iter().map(|&b| scale(u32::from(b).min(max))));
        }
    } else {
        for _ in 0..count {
            samples.push(scale(p.number("a sample value", max)?));
        }
    }
    Ok(StudentImage {
        width: w,
        height: h,
        pixels: samples
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    })
}
