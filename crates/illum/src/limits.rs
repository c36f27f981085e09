//! How much input a caller accepts: image size, samples, lights, objects, recursion depth,
//! triangles and file sizes, each with a clear error naming the key and the limit.
//!
//! Every input path applies one [`Limits`]: scene files ([`Scene::load_with_limits`](crate::Scene::load_with_limits)),
//! scene text ([`Scene::from_toml_with_limits`](crate::Scene::from_toml_with_limits)), OBJ and
//! MTL files ([`load_obj_with_limits`](crate::mesh::obj::load_obj_with_limits), which checks
//! the file size before reading and the triangle count while reading). The functions without
//! `_with_limits` use [`Limits::cli`], the generous defaults of the command line, under which a
//! user's big model loads (50 million triangles, 2 GiB files). [`Limits::lab`] is the strict set
//! for anything a web page can send.
//!
//! ```
//! use illum::{Limits, Scene};
//! let text = "[image]\nwidth = 4096\nheight = 64\n";
//! assert!(Scene::from_toml("big.toml", text).is_ok());
//! let e = Scene::from_toml_with_limits("big.toml", text, ".".as_ref(), &Limits::lab()).unwrap_err();
//! assert_eq!(
//!     e.to_string(),
//!     "big.toml:2:9: `image.width` is 4096: expected at most 1024 pixels (the lab limit)"
//! );
//! ```
//!
//! A file is read through [`read_limited`], which reads regular files only (a FIFO would block
//! and ignore signals, `/dev/zero` never end) and stops at the limit even when the file grows
//! while it is read, so memory stays bounded by the limit.

use std::io::Read;
use std::path::Path;

/// Upper bounds on what one input may ask for. Every field is a maximum, inclusive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest `image.width` and `image.height`, in pixels.
    pub max_image_side: u32,
    /// Largest `image.samples` (N × N rays per pixel).
    pub max_samples: u32,
    /// Most `[[light]]` tables.
    pub max_lights: usize,
    /// Most `[[object]]` tables.
    pub max_objects: usize,
    /// Largest `shading.max_depth` (reflection and refraction bounces).
    pub max_depth: u32,
    /// Largest specular exponent `n` of a material.
    pub max_exponent: f32,
    /// Most triangles, over all the meshes of a scene (and in one OBJ file read alone).
    pub max_triangles: usize,
    /// Largest scene file (or scene text), in bytes.
    pub max_scene_bytes: u64,
    /// Largest OBJ or MTL file, in bytes (each file on its own).
    pub max_mesh_bytes: u64,
    /// Largest texture file (PNG, JPEG, TGA), in bytes, each on its own.
    pub max_texture_bytes: u64,
    /// Most texels of one texture's full-size level (its mip levels add a third more); also
    /// the decoder's own bound, so a small file that inflates to a huge image is refused
    /// before it is inflated.
    pub max_texture_pixels: u64,
    /// What the limits are called in messages: "the default limit", "the lab limit".
    pub name: &'static str,
}

impl Default for Limits {
    /// [`Limits::cli`].
    fn default() -> Limits {
        Limits::cli()
    }
}

const KIB: u64 = 1024;
const MIB: u64 = 1024 * KIB;
const GIB: u64 = 1024 * MIB;

impl Limits {
    /// The command line's limits: the scene format's own maxima for image size (32768),
    /// samples (16) and depth (64), no bound on exponents, and room for big models: 50 million triangles, OBJ and
    /// MTL files up to 2 GiB, scene files up to 64 MiB, 100 000 lights and 10 million objects,
    /// textures of up to 8192 × 8192 texels in files of up to 512 MiB.
    #[must_use]
    pub const fn cli() -> Limits {
        Limits {
            max_image_side: 32_768,
            max_samples: 16,
            max_lights: 100_000,
            max_objects: 10_000_000,
            max_depth: 64,
            max_exponent: f32::MAX,
            max_triangles: 50_000_000,
            max_scene_bytes: 64 * MIB,
            max_mesh_bytes: 2 * GIB,
            max_texture_bytes: 512 * MIB,
            max_texture_pixels: 8192 * 8192,
            name: "default",
        }
    }

    /// Strict limits for input from a web page: 1024 × 1024 pixels, 4 × 4 samples, 8 lights,
    /// 64 objects, depth 8, exponents up to 1000 (the lab's slider), 1 million triangles, scene
    /// text up to 64 KiB, model files up to 64 MiB and textures up to 2048 × 2048 texels in 16 MiB. One such render is at most 1024² · 16 camera rays.
    #[must_use]
    pub const fn lab() -> Limits {
        Limits {
            max_image_side: 1024,
            max_samples: 4,
            max_lights: 8,
            max_objects: 64,
            max_depth: 8,
            max_exponent: 1000.0,
            max_triangles: 1_000_000,
            max_scene_bytes: 64 * KIB,
            max_mesh_bytes: 64 * MIB,
            max_texture_bytes: 16 * MIB,
            max_texture_pixels: 2048 * 2048,
            name: "lab",
        }
    }

    /// These limits, widened to admit what a scene already has: at least `objects` objects,
    /// `lights` lights, `triangles` triangles and `text_bytes` bytes of scene text. What a web
    /// page may ask of a scene the local user opened: the user chose its size, the page may not
    /// grow it (the image, samples and depth stay bounded).
    ///
    /// ```
    /// use illum::Limits;
    /// let l = Limits::lab().admitting(1000, 2, 70_000, 100);
    /// assert_eq!((l.max_objects, l.max_lights, l.max_image_side), (1000, 8, 1024));
    /// ```
    #[must_use]
    pub fn admitting(
        self,
        objects: usize,
        lights: usize,
        triangles: usize,
        text_bytes: u64,
    ) -> Limits {
        Limits {
            max_objects: self.max_objects.max(objects),
            max_lights: self.max_lights.max(lights),
            max_triangles: self.max_triangles.max(triangles),
            max_scene_bytes: self.max_scene_bytes.max(text_bytes),
            ..self
        }
    }

    /// `(the lab limit)`, for the end of a message.
    #[must_use]
    pub fn which(&self) -> String {
        format!("(the {} limit)", self.name)
    }
}

/// A byte count for people: `512 bytes`, `64 KiB`, `2.5 GiB`.
#[must_use]
pub fn human_bytes(n: u64) -> String {
    let (unit, name) = [(GIB, "GiB"), (MIB, "MiB"), (KIB, "KiB")]
        .into_iter()
        .find(|&(u, _)| n >= u)
        .unwrap_or((1, "bytes"));
    if unit == 1 {
        format!("{n} bytes")
    } else if n % unit == 0 {
        format!("{} {name}", n / unit)
    } else {
        format!("{:.1} {name}", n as f64 / unit as f64)
    }
}

/// Open `path` for reading if it is a regular file (after symbolic links): a FIFO, socket or
/// device is refused before it is opened, since opening a FIFO blocks until a writer comes
/// (and a blocked `open` does not see Ctrl-C's flag) and a device such as `/dev/zero` never
/// ends. The error, of kind [`std::io::ErrorKind::InvalidInput`], says what the path is.
///
/// # Errors
/// The path cannot be examined or opened, or it is not a regular file.
pub fn open_regular(path: &Path) -> std::io::Result<std::fs::File> {
    let not_regular = |m: &std::fs::Metadata| {
        let kind = file_kind(m);
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("it is {kind}, not a regular file: expected a file on disk"),
        )
    };
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    let file = std::fs::File::open(path)?;
    // The path may have been replaced between the two looks: check what was opened.
    let meta = file.metadata()?;
    if !meta.is_file() {
        return Err(not_regular(&meta));
    }
    Ok(file)
}

/// What a file that is not a regular file is, for a message.
fn file_kind(m: &std::fs::Metadata) -> &'static str {
    let t = m.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
    }
    "not a file"
}

/// Read at most `max` bytes of `path`, a regular file ([`open_regular`]): the whole file, or
/// an error of kind [`std::io::ErrorKind::FileTooLarge`] whose text says how large the file is
/// and what the limit is. `what` names the kind of file in that text ("a scene file", "an OBJ
/// file"). Never reads more than `max + 1` bytes, even from a file that grows meanwhile.
///
/// # Errors
/// The file cannot be opened or read, is not a regular file, or is larger than `max`.
pub fn read_limited(
    path: &Path,
    max: u64,
    what: &str,
    limits: &Limits,
) -> std::io::Result<Vec<u8>> {
    let file = open_regular(path)?;
    let size = file.metadata()?.len();
    if size > max {
        return Err(too_large_error(Some(size), max, what, limits));
    }
    // Room for the size the file has now and the one byte that shows whether it grew, so
    // a large file is read straight into place: grown from nothing, a 37 MB mesh was copied
    // through ever larger buffers, 30 ms of a 400 ms load. (Only a hint: a file that changes
    // meanwhile is read as `read_limited_from` reads any stream.)
    let room = usize::try_from(size).map_or(0, |s| s.saturating_add(1));
    read_into(Vec::with_capacity(room), file, max, what, limits)
}

/// [`read_limited`] for a stream already open (standard input, say): at most `max + 1` bytes
/// are read, so an endless one (`< /dev/zero`) is an error once it passes `max`.
///
/// # Errors
/// The stream cannot be read, or holds more than `max` bytes.
pub fn read_limited_from(
    file: impl Read,
    max: u64,
    what: &str,
    limits: &Limits,
) -> std::io::Result<Vec<u8>> {
    read_into(Vec::new(), file, max, what, limits)
}

/// [`read_limited_from`] into `bytes` (empty, with whatever room the caller expects to need).
fn read_into(
    mut bytes: Vec<u8>,
    file: impl Read,
    max: u64,
    what: &str,
    limits: &Limits,
) -> std::io::Result<Vec<u8>> {
    file.take(max.saturating_add(1)).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > max {
        return Err(too_large_error(None, max, what, limits));
    }
    Ok(bytes)
}

/// The error of a file over its limit: its size if known, the limit and which.
fn too_large_error(size: Option<u64>, max: u64, what: &str, limits: &Limits) -> std::io::Error {
    let size = size.map_or_else(
        || "larger than".to_owned(),
        |s| format!("{}, more than", human_bytes(s)),
    );
    std::io::Error::new(
        std::io::ErrorKind::FileTooLarge,
        format!(
            "the file is {size} the {} allowed for {what} {}",
            human_bytes(max),
            limits.which()
        ),
    )
}

/// A scene file's text, read within `limits.max_scene_bytes`; text that is not UTF-8 is an
/// error of kind [`std::io::ErrorKind::InvalidData`] naming the first bad byte.
///
/// # Errors
/// As [`read_limited`], or the text is not UTF-8.
pub fn read_scene_text(path: &Path, limits: &Limits) -> std::io::Result<String> {
    let bytes = read_limited(path, limits.max_scene_bytes, "a scene file", limits)?;
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "the file is not UTF-8 text (byte {} is not valid UTF-8)",
                e.utf8_error().valid_up_to() + 1
            ),
        )
    })
}

/// Text from bytes: UTF-8, with invalid sequences replaced by U+FFFD.
pub(crate) fn lossy_text(bytes: Vec<u8>) -> String {
    match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_limits_are_the_scene_formats_own_maxima() {
        // docs/scene-format.md: MAX_IMAGE_SIDE = 32768, MAX_SAMPLES = 16, MAX_DEPTH = 64.
        let l = Limits::cli();
        assert_eq!(
            (l.max_image_side, l.max_samples, l.max_depth),
            (32_768, 16, 64)
        );
        assert_eq!(Limits::default(), l);
    }

    #[test]
    fn lab_limits_are_stricter_everywhere() {
        let (c, l) = (Limits::cli(), Limits::lab());
        assert!(l.max_image_side < c.max_image_side);
        assert!(l.max_samples < c.max_samples);
        assert!(l.max_lights < c.max_lights);
        assert!(l.max_objects < c.max_objects);
        assert!(l.max_depth < c.max_depth);
        assert!(l.max_triangles < c.max_triangles);
        assert!(l.max_scene_bytes < c.max_scene_bytes);
        assert!(l.max_mesh_bytes < c.max_mesh_bytes);
    }

    #[test]
    fn human_bytes_reads_well() {
        assert_eq!(human_bytes(512), "512 bytes");
        assert_eq!(human_bytes(64 * 1024), "64 KiB");
        assert_eq!(human_bytes(3 * GIB / 2), "1.5 GiB");
    }

    #[test]
    fn read_limited_stops_at_the_limit_on_an_endless_stream() {
        let path = Path::new("/dev/zero");
        if !path.exists() {
            return;
        }
        let zero = std::fs::File::open(path).unwrap();
        let e = read_limited_from(zero, 1000, "a scene file", &Limits::lab()).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::FileTooLarge);
        assert_eq!(
            e.to_string(),
            "the file is larger than the 1000 bytes allowed for a scene file (the lab limit)"
        );
    }

    #[test]
    fn issue_24_dev_zero_and_fifos_are_refused_not_read() {
        let zero = Path::new("/dev/zero");
        if zero.exists() {
            let e = read_limited(zero, 1 << 40, "a scene file", &Limits::cli()).unwrap_err();
            assert_eq!(e.kind(), std::io::ErrorKind::InvalidInput);
            assert_eq!(
                e.to_string(),
                "it is a device, not a regular file: expected a file on disk"
            );
        }
        #[cfg(unix)]
        {
            // A FIFO with no writer: opening it would block for ever.
            let fifo = std::env::temp_dir().join(format!("illum-fifo-{}", std::process::id()));
            let _ = std::fs::remove_file(&fifo);
            if std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .is_ok_and(|s| s.success())
            {
                let e = read_limited(&fifo, 1000, "a scene file", &Limits::cli()).unwrap_err();
                assert_eq!(
                    e.to_string(),
                    "it is a FIFO (named pipe), not a regular file: expected a file on disk"
                );
                std::fs::remove_file(&fifo).unwrap();
            }
        }
        let dir = std::env::temp_dir();
        let e = read_limited(&dir, 1000, "a scene file", &Limits::cli()).unwrap_err();
        assert!(e.to_string().starts_with("it is a directory"), "{e}");
    }
}
