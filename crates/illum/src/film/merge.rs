//! Region parts and their sidecars, and merging parts back into the full image.
//!
//! `illum render --region X0,Y0,X1,Y1 -o part.png` writes the region as a PNG of its size and a
//! sidecar `part.png.json` naming the region, the full image's size, a hash of the scene and
//! the PNG settings. [`merge_files`] checks that a set of parts belongs together and tiles the
//! image exactly, and encodes the whole with the same settings, so the merged file has the
//! bytes a full render would have written.

use super::png::encode_rgb8;
use super::Compression;
use crate::film::Region;
use crate::scene::{Encoding, Scene};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The value of the sidecar's `format` key.
pub const SIDECAR_FORMAT: &str = "illum-region-1";

/// The 64-bit FNV-1a hash of `bytes`: stable across platforms and versions, for naming the
/// scene a part was rendered from.
///
/// ```
/// assert_eq!(illum::film::fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
/// assert_eq!(illum::film::fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
/// ```
#[must_use]
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The hash a region's sidecar carries: [`fnv1a64`] of the scene text after overrides, a NUL
/// byte, and the scene's settings after every other option was applied (the command line's
/// --width, --height, --model, …), in their canonical scene-file form
/// ([`Scene::settings_toml`]): parts rendered with different settings never merge.
#[must_use]
pub fn scene_hash(text: &str, scene: &Scene) -> u64 {
    let settings = scene.settings_toml();
    let mut bytes = Vec::with_capacity(text.len() + settings.len() + 1);
    bytes.extend_from_slice(text.as_bytes());
    bytes.push(0);
    bytes.extend_from_slice(settings.as_bytes());
    fnv1a64(&bytes)
}

/// What a part's sidecar says.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartInfo {
    /// The pixels of the full image this part holds.
    pub region: Region,
    /// The full image's width.
    pub width: u32,
    /// The full image's height.
    pub height: u32,
    /// [`fnv1a64`] of the scene as rendered (text after overrides, and command-line options).
    pub scene_hash: u64,
    /// The 8-bit encoding of the PNG.
    pub encoding: Encoding,
    /// The PNG compression, which the merged file uses too.
    pub compression: Compression,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SidecarJson {
    format: String,
    region: [u32; 4],
    width: u32,
    height: u32,
    scene_hash: String,
    encoding: String,
    compression: String,
}

fn encoding_name(e: Encoding) -> &'static str {
    match e {
        Encoding::Linear => "linear",
        Encoding::Srgb => "srgb",
    }
}

fn compression_name(c: Compression) -> &'static str {
    match c {
        Compression::Fast => "fast",
        Compression::Default => "default",
        Compression::Best => "best",
    }
}

impl PartInfo {
    /// The sidecar's JSON text.
    ///
    /// ```
    /// use illum::film::{Compression, PartInfo};
    /// use illum::render::Region;
    /// let info = PartInfo {
    ///     region: Region { x0: 0, y0: 0, x1: 32, y1: 16 },
    ///     width: 64,
    ///     height: 48,
    ///     scene_hash: 0x0123_4567_89ab_cdef,
    ///     encoding: illum::Encoding::Linear,
    ///     compression: Compression::Fast,
    /// };
    /// let json = info.to_json();
    /// assert!(json.contains(r#""scene_hash": "0123456789abcdef""#), "{json}");
    /// assert_eq!(PartInfo::from_json(&json).unwrap(), info);
    /// ```
    #[must_use]
    pub fn to_json(&self) -> String {
        // Written by hand, one key per line with the region on one, so it reads at a glance;
        // `from_json` takes any JSON layout.
        let r = self.region;
        format!(
            "{{\n  \"format\": \"{SIDECAR_FORMAT}\",\n  \"region\": [{}, {}, {}, {}],\n  \"width\": {},\n  \"height\": {},\n  \"scene_hash\": \"{:016x}\",\n  \"encoding\": \"{}\",\n  \"compression\": \"{}\"\n}}\n",
            r.x0,
            r.y0,
            r.x1,
            r.y1,
            self.width,
            self.height,
            self.scene_hash,
            encoding_name(self.encoding),
            compression_name(self.compression)
        )
    }

    /// Read a sidecar's JSON text.
    ///
    /// # Errors
    /// A message saying what is wrong and what was expected.
    pub fn from_json(text: &str) -> Result<PartInfo, String> {
        let j: SidecarJson = serde_json::from_str(text).map_err(|e| {
            format!("{e}: expected the JSON sidecar that `illum render --region` writes")
        })?;
        if j.format != SIDECAR_FORMAT {
            return Err(format!(
                "`format` is {:?}: expected {SIDECAR_FORMAT:?}",
                j.format
            ));
        }
        let [x0, y0, x1, y1] = j.region;
        let region = Region { x0, y0, x1, y1 };
        let max = crate::Limits::cli().max_image_side;
        if j.width == 0 || j.height == 0 || j.width > max || j.height > max {
            return Err(format!(
                "the image is {}×{}: expected 1 to {max} pixels a side",
                j.width, j.height
            ));
        }
        if x0 >= x1 || y0 >= y1 {
            return Err(format!(
                "`region` is [{x0}, {y0}, {x1}, {y1}]: expected X0 < X1 and Y0 < Y1 \
                 (columns X0..X1−1, rows Y0..Y1−1)"
            ));
        }
        if x1 > j.width || y1 > j.height {
            return Err(format!(
                "`region` is [{x0}, {y0}, {x1}, {y1}]: expected it inside the {}×{} image",
                j.width, j.height
            ));
        }
        let scene_hash = u64::from_str_radix(&j.scene_hash, 16)
            .ok()
            .filter(|_| j.scene_hash.len() == 16)
            .ok_or_else(|| {
                format!(
                    "`scene_hash` is {:?}: expected 16 hexadecimal digits",
                    j.scene_hash
                )
            })?;
        let encoding = match j.encoding.as_str() {
            "linear" => Encoding::Linear,
            "srgb" => Encoding::Srgb,
            other => {
                return Err(format!(
                    "`encoding` is {other:?}: expected \"linear\" or \"srgb\""
                ))
            }
        };
        let compression = match j.compression.as_str() {
            "fast" => Compression::Fast,
            "default" => Compression::Default,
            "best" => Compression::Best,
            other => {
                return Err(format!(
                    "`compression` is {other:?}: expected \"fast\", \"default\" or \"best\""
                ))
            }
        };
        Ok(PartInfo {
            region,
            width: j.width,
            height: j.height,
            scene_hash,
            encoding,
            compression,
        })
    }
}

/// The sidecar of a part: the PNG's path with `.json` added (`part.png` → `part.png.json`).
#[must_use]
pub fn sidecar_path(png: &Path) -> PathBuf {
    let mut s = png.as_os_str().to_owned();
    s.push(".json");
    PathBuf::from(s)
}

/// Parts that cannot be merged: each message names the offending parts and what was expected.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum MergeError {
    /// A part's sidecar cannot be read.
    #[error("merge: {part}: cannot read its sidecar {}: {cause} (expected the JSON file that `illum render --region` writes beside each part)", sidecar.display())]
    NoSidecar {
        /// The part.
        part: String,
        /// Where its sidecar should be.
        sidecar: PathBuf,
        /// Why it cannot be read.
        cause: std::io::Error,
    },
    /// A sidecar is not one of ours.
    #[error("merge: {}: {message}", sidecar.display())]
    BadSidecar {
        /// The sidecar.
        sidecar: PathBuf,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A part's PNG cannot be read.
    #[error("merge: {part}: cannot read: {cause}")]
    Unreadable {
        /// The part.
        part: String,
        /// Why.
        cause: std::io::Error,
    },
    /// A part is not a PNG the decoder reads.
    #[error("merge: {part}: not a PNG we can read: {cause}")]
    NotPng {
        /// The part.
        part: String,
        /// The decoder's error.
        cause: ::png::DecodingError,
    },
    /// A part's PNG is not 8-bit RGB.
    #[error("merge: {part}: the PNG is {color} at {depth}: expected 8-bit RGB, as illum writes")]
    NotRgb8 {
        /// The part.
        part: String,
        /// Its colour type.
        color: String,
        /// Its bit depth.
        depth: String,
    },
    /// A part's PNG is not its region's size.
    #[error("merge: {part}: the PNG is {width}×{height} but its sidecar's region {region} is {}×{}: expected the PNG `illum render --region {region}` wrote", region.width(), region.height())]
    WrongSize {
        /// The part.
        part: String,
        /// The PNG's width.
        width: u32,
        /// Its height.
        height: u32,
        /// The sidecar's region.
        region: Region,
    },
    /// No parts at all.
    #[error("merge: no parts given: expected the PNGs of the regions")]
    NoParts,
    /// Two parts of images of different sizes.
    #[error("merge: {a} and {b} are parts of different images: {a} of {}×{}, {b} of {}×{}; expected parts of one image", a_size.0, a_size.1, b_size.0, b_size.1)]
    DifferentImages {
        /// One part.
        a: String,
        /// Another.
        b: String,
        /// The first's full image size.
        a_size: (u32, u32),
        /// The second's.
        b_size: (u32, u32),
    },
    /// Two parts of different scenes.
    #[error("merge: {a} and {b} were rendered from different scenes (scene hash {a_hash:016x} and {b_hash:016x}): expected parts of one scene with the same --set and options")]
    DifferentScenes {
        /// One part.
        a: String,
        /// Another.
        b: String,
        /// The first's scene hash.
        a_hash: u64,
        /// The second's.
        b_hash: u64,
    },
    /// Two parts with different encodings.
    #[error("merge: {a} and {b} have different encodings ({a_encoding} and {b_encoding}): expected one encoding")]
    DifferentEncodings {
        /// One part.
        a: String,
        /// Another.
        b: String,
        /// The first's encoding.
        a_encoding: &'static str,
        /// The second's.
        b_encoding: &'static str,
    },
    /// Two parts with different PNG compression.
    #[error("merge: {a} and {b} were written with different compression ({a_compression} and {b_compression}): expected one --compression")]
    DifferentCompression {
        /// One part.
        a: String,
        /// Another.
        b: String,
        /// The first's compression.
        a_compression: &'static str,
        /// The second's.
        b_compression: &'static str,
    },
    /// A part's region is not inside the image.
    #[error("merge: {part}: region {message}")]
    Outside {
        /// The part.
        part: String,
        /// What is wrong with the region.
        message: String,
    },
    /// Two parts overlap.
    #[error("merge: {a} (region {a_region}) and {b} (region {b_region}) overlap in {both}: expected parts that do not overlap")]
    Overlap {
        /// One part.
        a: String,
        /// Its region.
        a_region: Region,
        /// Another.
        b: String,
        /// Its region.
        b_region: Region,
        /// Where they overlap.
        both: Region,
    },
    /// A region no part covers.
    #[error("merge: no part covers region {gap} ({missing} of the {width}×{height} image's pixels are missing): expected parts that tile the whole image; is a part missing?")]
    Gap {
        /// The first gap found, grown right and down.
        gap: Region,
        /// Pixels no part covers, in all.
        missing: u64,
        /// The image's width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// Pixels no part covers (found by area, for very many parts).
    #[error("merge: {missing} of the {width}×{height} image's pixels are not covered by any part: expected parts that tile the whole image; is a part missing?")]
    Uncovered {
        /// Pixels no part covers.
        missing: u64,
        /// The image's width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The merged image cannot be encoded.
    #[error("merge: encoding the merged image: {0}")]
    Encode(#[from] super::PngError),
}

/// One part, read: its name (as given), its sidecar and its 8-bit RGB pixels.
#[derive(Clone, Debug)]
pub struct Part {
    /// The PNG's path as given, for messages.
    pub name: String,
    /// Its sidecar.
    pub info: PartInfo,
    /// `region.width() × region.height() × 3` bytes, row-major.
    pub rgb: Vec<u8>,
}

/// The largest sidecar read, in bytes (ours are about 200).
const MAX_SIDECAR_BYTES: u64 = 64 * 1024;

/// Read a part: the PNG at `path` (a `.png.json` path means the PNG beside it) and its sidecar.
///
/// # Errors
/// [`MergeError`] naming the part if either cannot be read, the sidecar is not one of ours, or
/// the PNG is not an 8-bit RGB image of the region's size.
pub fn read_part(path: &Path) -> Result<Part, MergeError> {
    let (mut part, png_path) = read_head(path)?;
    let r = part.info.region;
    let mut rgb = vec![0; r.width() as usize * 3 * r.height() as usize];
    let row = r.width() as usize * 3;
    decode_rows(&part.name, &png_path, |j, src| {
        rgb[j * row..(j + 1) * row].copy_from_slice(src);
    })?;
    part.rgb = rgb;
    Ok(part)
}

/// A part's sidecar, checked against its PNG's header (no pixels read: `rgb` is empty), and
/// where the PNG is. The header's size must be the region's before any pixel is allocated, so
/// a PNG that claims more than its sidecar's region (a decompression bomb, a forged header) is
/// refused at once.
fn read_head(path: &Path) -> Result<(Part, PathBuf), MergeError> {
    let png_path = match path.to_str().and_then(|s| s.strip_suffix(".json")) {
        Some(p) if p.ends_with(".png") => PathBuf::from(p),
        _ => path.to_owned(),
    };
    let name = png_path.display().to_string();
    let side = sidecar_path(&png_path);
    let no_sidecar = |cause| MergeError::NoSidecar {
        part: name.clone(),
        sidecar: side.clone(),
        cause,
    };
    let bytes =
        crate::limits::read_limited(&side, MAX_SIDECAR_BYTES, "a sidecar", &crate::Limits::cli())
            .map_err(no_sidecar)?;
    let text = String::from_utf8(bytes).map_err(|_| MergeError::BadSidecar {
        sidecar: side.clone(),
        message: "it is not UTF-8 text: expected JSON".into(),
    })?;
    let info = PartInfo::from_json(&text).map_err(|message| MergeError::BadSidecar {
        sidecar: side.clone(),
        message,
    })?;
    let reader = open_png(&name, &png_path)?;
    let png = reader.info();
    let (color, depth) = reader.output_color_type();
    if color != ::png::ColorType::Rgb || depth != ::png::BitDepth::Eight || png.interlaced {
        return Err(MergeError::NotRgb8 {
            part: name,
            color: format!(
                "{color:?}{}",
                if png.interlaced { ", interlaced" } else { "" }
            ),
            depth: format!("{depth:?}"),
        });
    }
    let r = info.region;
    if (png.width, png.height) != (r.width(), r.height()) {
        return Err(MergeError::WrongSize {
            part: name,
            width: png.width,
            height: png.height,
            region: r,
        });
    }
    Ok((
        Part {
            name,
            info,
            rgb: Vec::new(),
        },
        png_path,
    ))
}

/// A PNG's decoder, its header read.
fn open_png(
    name: &str,
    png_path: &Path,
) -> Result<::png::Reader<std::io::BufReader<std::fs::File>>, MergeError> {
    let file = crate::limits::open_regular(png_path).map_err(|cause| MergeError::Unreadable {
        part: name.to_owned(),
        cause,
    })?;
    let mut decoder = ::png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(::png::Transformations::IDENTITY);
    decoder.read_info().map_err(|cause| MergeError::NotPng {
        part: name.to_owned(),
        cause,
    })
}

/// Decode a part's rows (checked by [`read_head`]) one at a time, handing each to `row` with
/// its index: no buffer of the part's size.
fn decode_rows(
    name: &str,
    png_path: &Path,
    mut row: impl FnMut(usize, &[u8]),
) -> Result<(), MergeError> {
    let mut reader = open_png(name, png_path)?;
    let not_png = |cause| MergeError::NotPng {
        part: name.to_owned(),
        cause,
    };
    let mut j = 0;
    while let Some(r) = reader.next_row().map_err(not_png)? {
        row(j, r.data());
        j += 1;
    }
    Ok(())
}

/// Check that `parts` belong to one image and tile it exactly, and assemble it: the PNG bytes,
/// encoded with the parts' encoding and compression, equal to those of the full render.
///
/// # Errors
/// [`MergeError`] naming the offending parts: no parts; parts that disagree on the full size,
/// the scene hash, the encoding or the compression; a region outside the image; two parts that
/// overlap; pixels that no part covers.
pub fn merge_parts(parts: &[Part]) -> Result<Vec<u8>, MergeError> {
    let (w, h) = check_parts(parts)?;
    let f = &parts[0].info;
    let row = w as usize * 3;
    let mut data = vec![0u8; row * h as usize];
    for p in parts {
        let r = p.info.region;
        let pw = r.width() as usize * 3;
        for (j, src) in p.rgb.chunks_exact(pw).enumerate() {
            let start = (r.y0 as usize + j) * row + r.x0 as usize * 3;
            data[start..start + pw].copy_from_slice(src);
        }
    }
    Ok(encode_rgb8(w, h, &data, f.encoding, f.compression)?)
}

/// That `parts` (their sidecars) belong to one image and tile it exactly; its size.
fn check_parts(parts: &[Part]) -> Result<(u32, u32), MergeError> {
    let first = parts.first().ok_or(MergeError::NoParts)?;
    let f = &first.info;
    for p in &parts[1..] {
        let i = &p.info;
        let (a, b) = (&first.name, &p.name);
        let (a, b) = (a.clone(), b.clone());
        if (i.width, i.height) != (f.width, f.height) {
            return Err(MergeError::DifferentImages {
                a,
                b,
                a_size: (f.width, f.height),
                b_size: (i.width, i.height),
            });
        }
        if i.scene_hash != f.scene_hash {
            return Err(MergeError::DifferentScenes {
                a,
                b,
                a_hash: f.scene_hash,
                b_hash: i.scene_hash,
            });
        }
        if i.encoding != f.encoding {
            return Err(MergeError::DifferentEncodings {
                a,
                b,
                a_encoding: encoding_name(f.encoding),
                b_encoding: encoding_name(i.encoding),
            });
        }
        if i.compression != f.compression {
            return Err(MergeError::DifferentCompression {
                a,
                b,
                a_compression: compression_name(f.compression),
                b_compression: compression_name(i.compression),
            });
        }
    }
    let (w, h) = (f.width, f.height);
    for p in parts {
        p.info
            .region
            .check_inside(w, h)
            .map_err(|message| MergeError::Outside {
                part: p.name.clone(),
                message,
            })?;
    }
    check_tiling(parts, w, h)?;
    Ok((w, h))
}

/// Read the parts at `paths` and [`merge_parts`] them.
///
/// # Errors
/// As [`read_part`] and [`merge_parts`].
pub fn merge_files(paths: &[PathBuf]) -> Result<Vec<u8>, MergeError> {
    // The sidecars and headers first, all checked before any pixel is read; then each part's
    // rows decoded straight into the image, so memory is the image's and no more.
    let heads = paths
        .iter()
        .map(|p| read_head(p))
        .collect::<Result<Vec<_>, _>>()?;
    let parts: Vec<Part> = heads.iter().map(|(p, _)| p.clone()).collect();
    let (w, h) = check_parts(&parts)?;
    let f = &parts[0].info;
    let row = w as usize * 3;
    let mut data = vec![0u8; row * h as usize];
    for (p, png_path) in &heads {
        let r = p.info.region;
        let pw = r.width() as usize * 3;
        decode_rows(&p.name, png_path, |j, src| {
            let start = (r.y0 as usize + j) * row + r.x0 as usize * 3;
            data[start..start + pw].copy_from_slice(&src[..pw]);
        })?;
    }
    Ok(encode_rgb8(w, h, &data, f.encoding, f.compression)?)
}

/// No overlap, no gap: on the grid of every distinct region edge, each cell must be covered
/// exactly once.
fn check_tiling(parts: &[Part], w: u32, h: u32) -> Result<(), MergeError> {
    let mut xs: Vec<u32> = vec![0, w];
    let mut ys: Vec<u32> = vec![0, h];
    for p in parts {
        let r = p.info.region;
        xs.extend([r.x0, r.x1]);
        ys.extend([r.y0, r.y1]);
    }
    xs.sort_unstable();
    xs.dedup();
    ys.sort_unstable();
    ys.dedup();
    let (nx, ny) = (xs.len() - 1, ys.len() - 1);
    if nx * ny > MAX_GRID_CELLS {
        return check_tiling_pairwise(parts, w, h);
    }
    // Which part first covers each cell (usize::MAX: none).
    let mut owner = vec![usize::MAX; nx * ny];
    for (k, p) in parts.iter().enumerate() {
        let r = p.info.region;
        let (i0, i1) = (cell(&xs, r.x0), cell(&xs, r.x1));
        let (j0, j1) = (cell(&ys, r.y0), cell(&ys, r.y1));
        for j in j0..j1 {
            for i in i0..i1 {
                let o = &mut owner[j * nx + i];
                if *o != usize::MAX {
                    let (a, b) = (&parts[*o], p);
                    let both = a.info.region.intersection(&r).expect("they share a cell");
                    return Err(MergeError::Overlap {
                        a: a.name.clone(),
                        a_region: a.info.region,
                        b: b.name.clone(),
                        b_region: r,
                        both,
                    });
                }
                *o = k;
            }
        }
    }
    if let Some(c) = owner.iter().position(|&o| o == usize::MAX) {
        let (i, j) = (c % nx, c / nx);
        // Grow the gap to the right, then down, while it stays uncovered.
        let mut i1 = i + 1;
        while i1 < nx && owner[j * nx + i1] == usize::MAX {
            i1 += 1;
        }
        let mut j1 = j + 1;
        while j1 < ny && (i..i1).all(|ii| owner[j1 * nx + ii] == usize::MAX) {
            j1 += 1;
        }
        let gap = Region {
            x0: xs[i],
            y0: ys[j],
            x1: xs[i1],
            y1: ys[j1],
        };
        let missing: u64 = owner
            .iter()
            .enumerate()
            .filter(|(_, &o)| o == usize::MAX)
            .map(|(c, _)| {
                let (i, j) = (c % nx, c / nx);
                u64::from(xs[i + 1] - xs[i]) * u64::from(ys[j + 1] - ys[j])
            })
            .sum();
        return Err(MergeError::Gap {
            gap,
            missing,
            width: w,
            height: h,
        });
    }
    Ok(())
}

/// The index of coordinate `v` in the sorted, deduplicated `edges`.
fn cell(edges: &[u32], v: u32) -> usize {
    edges.binary_search(&v).expect("every edge is in the list")
}

/// Beyond this many cells of edges, [`check_tiling`] compares parts pairwise instead.
const MAX_GRID_CELLS: usize = 1 << 24;

/// The same check for irregular tilings of very many parts: no two overlap, and together they
/// cover the image's area.
fn check_tiling_pairwise(parts: &[Part], w: u32, h: u32) -> Result<(), MergeError> {
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by_key(|&k| (parts[k].info.region.y0, parts[k].info.region.x0));
    for (n, &a) in order.iter().enumerate() {
        let ra = parts[a].info.region;
        for &b in &order[n + 1..] {
            let rb = parts[b].info.region;
            if rb.y0 >= ra.y1 {
                break;
            }
            if let Some(both) = ra.intersection(&rb) {
                return Err(MergeError::Overlap {
                    a: parts[a].name.clone(),
                    a_region: ra,
                    b: parts[b].name.clone(),
                    b_region: rb,
                    both,
                });
            }
        }
    }
    let covered: u64 = parts.iter().map(|p| p.info.region.area()).sum();
    let all = u64::from(w) * u64::from(h);
    if covered < all {
        return Err(MergeError::Uncovered {
            missing: all - covered,
            width: w,
            height: h,
        });
    }
    Ok(())
}
