//! Reader of Wavefront OBJ files: positions, normals, texture coordinates and polygonal faces (fan-triangulated),
//! with their materials from the `mtllib` files and their smoothing groups.
//!
//! Every error names the file, line and column and says what was found and what was expected;
//! whatever is valid OBJ but not used here (lines, points, free-form
//! geometry, unknown statements) is skipped, the unused ones with a warning. The reader runs in
//! time linear in the size of its input and never panics.

use std::collections::hash_map::Entry;
use std::collections::HashMap;
use std::path::Path;

use glam::{Vec2, Vec3A};

use super::error::{parse_f32, shown, Line, MeshError, Source, Token, Tokens, Warnings};
use super::mtl::{parse_mtl_with_warnings, MtlMaterial};
use crate::limits::Limits;

/// The geometry and materials of an OBJ file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObjModel {
    /// Vertex positions (`v`), in file order; a `w` component and vertex colours are dropped.
    pub positions: Vec<Vec3A>,
    /// Vertex normals (`vn`) as in the file, not normalised.
    pub normals: Vec<Vec3A>,
    /// Texture coordinates (`vt`): u and v (0 when absent); a `w` is dropped. OBJ's v = 0 is
    /// the image's bottom row.
    pub texcoords: Vec<Vec2>,
    /// The faces, each polygon fan-triangulated from its first vertex, in file order.
    pub triangles: Vec<ObjTriangle>,
    /// The materials of all `mtllib` files, in the order they were read.
    pub materials: Vec<MtlMaterial>,
    /// `file:line: message` for each thing skipped: an unknown or unsupported statement, a
    /// material library that is missing, line (`l`) and point (`p`) primitives, a `usemtl` name
    /// no library defines. At most 1000 are kept; a last one then counts the rest.
    pub warnings: Vec<String>,
}

/// One triangle of an [`ObjModel`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjTriangle {
    /// Indices into [`ObjModel::positions`] (0-based).
    pub v: [u32; 3],
    /// Indices into [`ObjModel::normals`] (0-based), when every corner of the face had one.
    pub n: Option<[u32; 3]>,
    /// Indices into [`ObjModel::texcoords`] (0-based), when every corner of the face had one.
    pub t: Option<[u32; 3]>,
    /// Index into [`ObjModel::materials`], or `None` before any `usemtl` or when its name is
    /// not defined by any library. `usemtl` may come before the `mtllib` that defines the
    /// name; when several libraries define a name, the first definition is used (a warning).
    pub material: Option<u32>,
    /// The smoothing group (`s N`); 0 means off (`s off`, `s 0`, or no `s` yet).
    pub smoothing_group: u32,
}

/// Reads the OBJ file at `path` and the `mtllib` files it names, relative to its folder.
///
/// A material library that is missing or cannot be read is a warning, not an error; one that
/// can be read must be valid MTL. Errors name the file as `path` names it (and a library as
/// the OBJ's folder joined with its name). Text that is not valid UTF-8 is read with the
/// invalid bytes replaced by U+FFFD. See [`parse_obj`] for the syntax accepted.
pub fn load_obj(path: &Path) -> Result<ObjModel, MeshError> {
    load_obj_with_limits(path, &Limits::cli())
}

/// [`load_obj`] within `limits`: the OBJ file and each MTL library may have at most
/// [`Limits::max_mesh_bytes`] (checked before reading, and the read stops there whatever the
/// file system says), and the model at most [`Limits::max_triangles`] triangles (checked as
/// each face is read, so an oversized model is refused before it is all in memory). A library
/// over the size limit is an error, not the warning of a missing one.
///
/// # Errors
/// As [`load_obj`], and [`MeshError::Io`] of kind [`std::io::ErrorKind::FileTooLarge`] or
/// [`MeshError::Parse`] at the face that crosses the triangle limit.
pub fn load_obj_with_limits(path: &Path, limits: &Limits) -> Result<ObjModel, MeshError> {
    // A model is a regular file: a FIFO would block, a device (`/dev/zero`) never end.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return Err(MeshError::Io {
            path: path.to_path_buf(),
            cause: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a regular file (a model must be an OBJ file on disk)",
            ),
        });
    }
    let text = read_text(path, limits, "an OBJ file")?;
    let folder = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut too_large = None;
    let mut loader = |name: &str| {
        let file = folder.join(name);
        // Only regular files: a FIFO or a device named by `mtllib` must not block or flood us.
        if !std::fs::metadata(&file).is_ok_and(|m| m.is_file()) {
            return None;
        }
        match read_text(&file, limits, "an MTL file") {
            Ok(text) => Some((file.display().to_string(), text)),
            Err(e) => {
                if matches!(&e, MeshError::Io { cause, .. } if cause.kind() == std::io::ErrorKind::FileTooLarge)
                {
                    too_large.get_or_insert(e);
                }
                None
            }
        }
    };
    let result = parse_obj_with_limits(&path.display().to_string(), &text, &mut loader, limits);
    match too_large {
        Some(e) => Err(e),
        None => result,
    }
}

fn read_text(path: &Path, limits: &Limits, what: &str) -> Result<String, MeshError> {
    let bytes = crate::limits::read_limited(path, limits.max_mesh_bytes, what, limits).map_err(
        |cause| MeshError::Io {
            path: path.to_path_buf(),
            cause,
        },
    )?;
    Ok(crate::limits::lossy_text(bytes))
}

/// Parses OBJ text; `file` names it in errors and warnings.
///
/// `mtl_loader(name)` returns a material library's display name (for its errors) and text, or
/// `None` when it is missing (a warning). It is called once for each distinct name, and for an
/// `mtllib` line of several words first with the whole rest of the line (see below).
///
/// Accepted:
/// * `v x y z`, `v x y z w`, `v x y z r g b` (`w` and colours are dropped); `vn x y z`;
///   `vt u [v [w]]` (u and v kept, w dropped).
/// * `f` with 3 or more corners, each `v`, `v/vt`, `v//vn` or `v/vt/vn`; the forms may be
///   mixed within a face. Indices are 1-based; negative ones count back from the last element
///   defined so far (`-1` is the last). 0, and indices past what is defined, are errors. A
///   face's normals are used only when all its corners have one. Degenerate faces (a vertex
///   repeated) are kept.
/// * `o`, `g` (names unused); `s off`, `s 0`, `s N`; `usemtl name`; `mtllib` with one or more
///   names. A library name may contain spaces: the whole rest of the line is tried as one name
///   first, and only if that is not found is each space-separated word tried as a name.
/// * `l` and `p` (skipped with a warning), any other statement (skipped with a warning, never
///   an error).
/// * Comments (`#` at the start of a line or after whitespace), blank lines, leading
///   whitespace, CRLF line ends, a UTF-8 byte order mark, a backslash at the end of a line to
///   continue it on the next.
/// * Numbers as `.5`, `1.`, `+1`, `1e-5`, `1E+03`, `-0`; values below the smallest `f32`
///   round to zero. NaN, infinity and values that overflow `f32` (`1e39`) are errors.
///
/// ```
/// use illum::mesh::obj::parse_obj;
///
/// let text = "mtllib box.mtl\n\
///             v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
///             usemtl red\n\
///             f 1 2 3 4\n";
/// let mut libraries = |name: &str| {
///     (name == "box.mtl").then(|| (name.to_string(), "newmtl red\nKd 1 0 0\n".to_string()))
/// };
/// let model = parse_obj("box.obj", text, &mut libraries)?;
/// assert_eq!(model.positions.len(), 4);
/// assert_eq!(model.triangles.len(), 2); // the quad, fan-triangulated
/// assert_eq!(model.triangles[1].v, [0, 2, 3]);
/// assert_eq!(model.materials[model.triangles[0].material.unwrap() as usize].kd, Some([1.0, 0.0, 0.0]));
///
/// let err = parse_obj("bad.obj", "v 0 0 0\nf 1 1 9\n", &mut |_| None).unwrap_err();
/// assert_eq!(
///     err.to_string(),
///     "bad.obj:2:7: `f` refers to vertex 9, but only 1 vertex is defined so far \
///      (indices are 1-based; negative indices count back from the last vertex)"
/// );
/// # Ok::<(), illum::mesh::MeshError>(())
/// ```
pub fn parse_obj(
    file: &str,
    text: &str,
    mtl_loader: &mut dyn FnMut(&str) -> Option<(String, String)>,
) -> Result<ObjModel, MeshError> {
    parse_obj_with_limits(file, text, mtl_loader, &Limits::cli())
}

/// [`parse_obj`] with at most [`Limits::max_triangles`] triangles: the face that would add
/// one more is an error at its line, and nothing more is read.
///
/// ```
/// use illum::{mesh::obj::parse_obj_with_limits, Limits};
/// let limits = Limits { max_triangles: 1, ..Limits::lab() };
/// let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n";
/// let e = parse_obj_with_limits("two.obj", text, &mut |_| None, &limits).unwrap_err();
/// assert_eq!(
///     e.to_string(),
///     "two.obj:5:1: `f`: this face makes more than 1 triangles: expected at most 1 (the lab limit)"
/// );
/// ```
///
/// # Errors
/// As [`parse_obj`], and a [`MeshError::Parse`] at the face that crosses the limit.
pub fn parse_obj_with_limits(
    file: &str,
    text: &str,
    mtl_loader: &mut dyn FnMut(&str) -> Option<(String, String)>,
    limits: &Limits,
) -> Result<ObjModel, MeshError> {
    if text.len() as u64 > limits.max_mesh_bytes {
        return Err(MeshError::Parse {
            file: file.to_owned(),
            line: 1,
            column: 1,
            message: format!(
                "the text is {}, more than the {} allowed for an OBJ file {}",
                crate::limits::human_bytes(text.len() as u64),
                crate::limits::human_bytes(limits.max_mesh_bytes),
                limits.which()
            ),
        });
    }
    if let Some(model) = parallel::parse(file, text, mtl_loader, limits) {
        return model;
    }
    let mut parser = Parser::new(limits, mtl_loader, None);
    let mut source = Source::new(file, text);
    loop {
        if source.plain(|line| parser.plain(line)) {
            continue;
        }
        let Some(line) = source.next_line() else {
            break;
        };
        parser.statement(&line)?;
    }
    Ok(parser.finish())
}

/// What an index of a face corner refers to, for messages.
#[derive(Clone, Copy)]
enum Kind {
    Vertex,
    TexCoord,
    Normal,
}

impl Kind {
    fn one(self) -> &'static str {
        match self {
            Kind::Vertex => "vertex",
            Kind::TexCoord => "texture coordinate",
            Kind::Normal => "normal",
        }
    }

    fn many(self) -> &'static str {
        match self {
            Kind::Vertex => "vertices",
            Kind::TexCoord => "texture coordinates",
            Kind::Normal => "normals",
        }
    }
}

/// What a part of a file read on its own ([`parallel`]) does not know yet, and defers.
#[derive(Debug, Default)]
struct Deferred {
    /// Per kind (vertex, texture coordinate, normal): how many elements of that kind the file
    /// must define before this part for every positive index in it to be valid.
    need: [usize; 3],
    /// The `mtllib` statements: where each starts (byte offset in the part, physical line),
    /// read in file order once the parts are joined.
    mtllibs: Vec<(usize, usize)>,
    /// How many triangles come before the part's first `usemtl` and first `s`: they have the
    /// material and smoothing group the previous part ends with (`None`: all of them).
    before_usemtl: Option<usize>,
    before_s: Option<usize>,
    /// Where the line being read starts (byte offset, physical line).
    at: (usize, usize),
}

impl Deferred {
    /// Note that 1-based `index` of element kind `kind` was used in a part that defines `count`
    /// of that kind itself: an index past them needs `index − count` from the parts before.
    fn needs(&mut self, kind: usize, index: usize, count: usize) {
        self.need[kind] = self.need[kind].max(index.saturating_sub(count));
    }
}

/// A `usemtl` name, and the line of its first use (for the warning if no library defines it).
struct UsemtlName {
    name: String,
    first_use: String,
}

/// A plain line (see [`Parser::plain`]) read field by field in one pass over its bytes: each
/// field is found, checked to hold only the bytes of decimal numbers and read, byte by byte,
/// all at once (a check of the whole line, then a search for each field, then a reading of
/// each number were three passes, and most of a large file's reading).
struct PlainLine<'a> {
    text: &'a str,
    /// Where the next field's search starts.
    at: usize,
}

impl PlainLine<'_> {
    /// The bytes after the last field: blanks, then the break (`\n` or `\r\n`). The line's
    /// length with its break, or `None` if anything else follows (another field, a comment, a
    /// backslash, the end of the text without a break).
    #[inline]
    fn end(&self) -> Option<usize> {
        let i = self.skip_blanks();
        match &self.text.as_bytes()[i..] {
            [b'\n', ..] => Some(i + 1),
            [b'\r', b'\n', ..] => Some(i + 2),
            _ => None,
        }
    }

    /// Where the next field starts: `at` past the blanks.
    #[inline(always)]
    fn skip_blanks(&self) -> usize {
        let b = self.text.as_bytes();
        let mut i = self.at;
        while matches!(b.get(i), Some(b' ' | b'\t')) {
            i += 1;
        }
        i
    }

    /// Whether the byte at `i` ends a field: a blank or a line break.
    #[inline(always)]
    fn ends_at(&self, i: usize) -> bool {
        matches!(
            self.text.as_bytes().get(i),
            Some(b' ' | b'\t' | b'\n' | b'\r')
        )
    }

    /// The next field: after blanks, the bytes `0-9 . + - e E` up to a blank or a line break,
    /// and at least one of them; `None` at anything else.
    fn field(&mut self) -> Option<&str> {
        let start = self.skip_blanks();
        let b = self.text.as_bytes();
        let mut i = start;
        while matches!(
            b.get(i),
            Some(b'0'..=b'9' | b'.' | b'+' | b'-' | b'e' | b'E')
        ) {
            i += 1;
        }
        if i == start || !self.ends_at(i) {
            return None;
        }
        self.at = i;
        // The field is ASCII, so its ends are character boundaries.
        Some(&self.text[start..i])
    }

    /// The next field read as `str::parse::<f32>` reads it (`None` where that fails), the
    /// plain decimals of a large file by a shortcut: an optional `-`, then digits with at most
    /// one `.`, nine characters or fewer (so k ≤ 8 digits after the point) and a value
    /// m·10⁻ᵏ with m < 2²⁴, is m / 10ᵏ in one division. Both m and 10ᵏ are exact in f32
    /// (10⁸ = 2⁸·5⁸, 5⁸ < 2²⁴), so its one rounding gives the correctly rounded value, which
    /// `parse` also gives (Clinger, "How to read floating point numbers accurately", 1990).
    /// Anything else goes to `parse`.
    ///
    /// `0.951057` is 951057 / 10⁶ rounded: the f32 nearest 0.951057.
    #[inline(always)]
    fn number(&mut self) -> Option<f32> {
        /// 10ᵏ for k = 0 ..= 8, each exact.
        const POWERS: [f32; 9] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8];
        let b = self.text.as_bytes();
        let start = self.skip_blanks();
        let negative = b.get(start) == Some(&b'-');
        let mut i = start + usize::from(negative);
        // The digits (a tenth may wrap `m`: the count then sends the field to `parse`), and
        // the point's place among them.
        let (mut m, mut digits, mut point) = (0u32, 0usize, None);
        loop {
            match b.get(i) {
                Some(&c) if c.is_ascii_digit() => {
                    m = m.wrapping_mul(10).wrapping_add(u32::from(c - b'0'));
                    digits += 1;
                }
                Some(b'.') if point.is_none() => point = Some(digits),
                _ => break,
            }
            i += 1;
        }
        // The shortcut's form is the whole field when a blank or a break follows; a field
        // that goes on (`e`, `+`, another `.` or `-`), a lone `.` or `-`, or too many digits
        // are read whole by `parse`.
        if !self.ends_at(i)
            || digits == 0
            || digits + usize::from(point.is_some()) > 9
            || m >= 1 << 24
        {
            return self.field()?.parse().ok();
        }
        self.at = i;
        let v = m as f32 / POWERS[point.map_or(0, |p| digits - p)];
        Some(if negative { -v } else { v })
    }

    /// The next field as a face's vertex index: 1 to nine digits, nothing else.
    #[inline(always)]
    fn index(&mut self) -> Option<u32> {
        let b = self.text.as_bytes();
        let start = self.skip_blanks();
        let (mut i, mut index) = (start, 0u32);
        while let Some(&c) = b.get(i).filter(|c| c.is_ascii_digit()) {
            index = index.wrapping_mul(10).wrapping_add(u32::from(c - b'0'));
            i += 1;
        }
        if !(1..=9).contains(&(i - start)) || !self.ends_at(i) {
            return None;
        }
        self.at = i;
        Some(index)
    }
}

struct Parser<'l> {
    limits: &'l Limits,
    positions: Vec<Vec3A>,
    normals: Vec<Vec3A>,
    texcoords: Vec<Vec2>,
    /// While parsing, `material` holds an index into `usemtl_names`; `finish` resolves it.
    triangles: Vec<ObjTriangle>,
    materials: Vec<MtlMaterial>,
    warnings: Warnings,
    usemtl_names: Vec<UsemtlName>,
    usemtl_ids: HashMap<String, u32>,
    current_material: Option<u32>,
    smoothing_group: u32,
    /// Library names asked for so far, and whether they were found.
    libraries: HashMap<String, bool>,
    /// Scratch: the current face's (vertex, normal, texture coordinate) corners.
    corners: Vec<(u32, Option<u32>, Option<u32>)>,
    loader: &'l mut dyn FnMut(&str) -> Option<(String, String)>,
    /// Reading a part of a file on its own ([`parallel`]): what it defers.
    deferred: Option<Deferred>,
}

/// Statements of the OBJ spec that this reader does not use (free-form geometry, its
/// attributes, display and render attributes), and common extensions (`vw` skin weights,
/// `t` subdivision tags): skipped with a warning that says they are not supported.
const UNSUPPORTED: &[&str] = &[
    "vp",
    "cstype",
    "deg",
    "bmat",
    "step",
    "curv",
    "curv2",
    "surf",
    "parm",
    "trim",
    "hole",
    "scrv",
    "sp",
    "end",
    "con",
    "mg",
    "bevel",
    "c_interp",
    "d_interp",
    "lod",
    "usemap",
    "maplib",
    "shadow_obj",
    "trace_obj",
    "ctech",
    "stech",
    "call",
    "csh",
    "res",
    "vw",
    "t",
];

impl<'l> Parser<'l> {
    fn new(
        limits: &'l Limits,
        loader: &'l mut dyn FnMut(&str) -> Option<(String, String)>,
        deferred: Option<Deferred>,
    ) -> Parser<'l> {
        Parser {
            limits,
            positions: Vec::new(),
            normals: Vec::new(),
            texcoords: Vec::new(),
            triangles: Vec::new(),
            materials: Vec::new(),
            warnings: Warnings::default(),
            usemtl_names: Vec::new(),
            usemtl_ids: HashMap::new(),
            current_material: None,
            smoothing_group: 0,
            libraries: HashMap::new(),
            corners: Vec::new(),
            loader,
            deferred,
        }
    }

    /// The 0-based index that face index `text` (at byte `off`) refers to: [`resolve`] over
    /// the elements of `kind` defined so far. Reading a part on its own, a positive index past
    /// the part's own elements refers to an earlier part's (noted in [`Deferred::need`]), and
    /// a negative one sends the file to be read whole.
    fn index(
        &mut self,
        line: &Line<'_>,
        off: usize,
        text: &str,
        kind: Kind,
    ) -> Result<u32, MeshError> {
        let (count, k) = match kind {
            Kind::Vertex => (self.positions.len(), 0),
            Kind::TexCoord => (self.texcoords.len(), 1),
            Kind::Normal => (self.normals.len(), 2),
        };
        let value = parse_index(text);
        if let Some(d) = &mut self.deferred {
            match value {
                Some(v) if v > count as i64 && v <= i64::from(u32::MAX) => {
                    d.needs(k, v as usize, count);
                    return Ok((v - 1) as u32);
                }
                // A negative index counts back over earlier parts: the file is read whole.
                Some(v) if v < 0 => {
                    return Err(line.error(off, "a negative index: read the file whole"));
                }
                _ => {}
            }
        }
        resolve(line, off, text, value, count, kind)
    }

    /// The two statements that make up nearly all of a large file, `v x y z` and `f i j k`,
    /// read from the start of `text` if it is a *plain* line: a keyword letter, a space or
    /// tab, then only spaces, tabs and the characters of decimal numbers (`0-9 . + - e E`),
    /// ended by `\n` or `\r\n`. Such a line has no comment and no continuation and is not
    /// blank, so it is the whole logical line [`Source::next_line`] would return. This reads
    /// it without the general path's tokens, spans and messages, into what
    /// [`Parser::statement`] makes of it, and gives its length with its break.
    ///
    /// `None` for any line this does not take exactly as it stands: not plain, another
    /// keyword, another count of numbers, a number that does not parse or is not finite, an
    /// index with a sign or of more than nine digits or not among the vertices defined so far
    /// (in a part read on its own: past them is deferred, as the general path defers it), a
    /// face past the triangle limit. The general path then reads that line, and reports what
    /// is wrong with it.
    fn plain(&mut self, text: &str) -> Option<usize> {
        let mut line = PlainLine { text, at: 2 };
        match text.as_bytes() {
            [b'v', b' ' | b'\t', ..] => {
                let mut xyz = [0.0f32; 3];
                for x in &mut xyz {
                    let v = line.number()?;
                    if !v.is_finite() {
                        return None;
                    }
                    *x = v;
                }
                let len = line.end()?;
                self.positions.push(Vec3A::from_array(xyz));
                Some(len)
            }
            [b'f', b' ' | b'\t', ..] => {
                let defined = self.positions.len() as u64;
                let mut v = [0u32; 3];
                for corner in &mut v {
                    let index = u64::from(line.index()?);
                    if index == 0 || (index > defined && self.deferred.is_none()) {
                        return None;
                    }
                    *corner = (index - 1) as u32;
                }
                let len = line.end()?;
                if self.triangles.len() >= self.limits.max_triangles {
                    return None;
                }
                // Read in parts, an index past this part's own vertices is deferred as
                // `Parser::index` defers it (once the whole line is taken).
                if let Some(d) = &mut self.deferred {
                    for &c in &v {
                        d.needs(0, c as usize + 1, defined as usize);
                    }
                }
                self.triangles.push(ObjTriangle {
                    v,
                    n: None,
                    t: None,
                    material: self.current_material,
                    smoothing_group: self.smoothing_group,
                });
                Some(len)
            }
            _ => None,
        }
    }

    fn statement(&mut self, line: &Line<'_>) -> Result<(), MeshError> {
        let mut tokens = line.tokens();
        let Some(keyword) = tokens.next() else {
            return Ok(());
        };
        match keyword.s {
            "v" => self.vertex(line, keyword, tokens),
            "vn" => {
                let [x, y, z] = numbers::<3>(line, keyword, tokens, 3, "3 numbers (x y z)")?;
                self.normals.push(Vec3A::new(x, y, z));
                Ok(())
            }
            "vt" => {
                let [u, v, _] =
                    numbers::<3>(line, keyword, tokens, 1, "1 to 3 numbers (u [v [w]])")?;
                self.texcoords.push(Vec2::new(u, v));
                Ok(())
            }
            "f" => self.face(line, keyword, tokens),
            "o" | "g" => Ok(()),
            "s" => self.smoothing(line, keyword, tokens),
            "usemtl" => {
                self.usemtl(line, keyword);
                Ok(())
            }
            "mtllib" => self.mtllib(line, keyword),
            "l" | "p" => {
                let what = if keyword.s == "l" { "line" } else { "point" };
                self.warnings.push(|| {
                    line.warning(&format!(
                        "`{}` ({what} primitive) skipped: only faces are loaded",
                        keyword.s
                    ))
                });
                Ok(())
            }
            other if UNSUPPORTED.contains(&other) => {
                self.warnings.push(|| {
                    line.warning(&format!("`{other}` is not supported; statement skipped"))
                });
                Ok(())
            }
            other => {
                self.warnings.push(|| {
                    line.warning(&format!("unknown statement `{}` skipped", shown(other)))
                });
                Ok(())
            }
        }
    }

    fn vertex(
        &mut self,
        line: &Line<'_>,
        keyword: Token<'_>,
        tokens: Tokens<'_>,
    ) -> Result<(), MeshError> {
        const EXPECTED: &str = "3 numbers (x y z), optionally followed by w or by a colour r g b";
        let mut values = [0.0f32; 6];
        let mut count = 0;
        for token in tokens {
            if count == values.len() {
                return Err(line.error(
                    token.off,
                    format!("`v` takes {EXPECTED}; found more than 6 numbers"),
                ));
            }
            values[count] = parse_f32(line, token, "v")?;
            count += 1;
        }
        if !matches!(count, 3 | 4 | 6) {
            return Err(line.error(keyword.off, format!("`v` takes {EXPECTED}; found {count}")));
        }
        self.positions
            .push(Vec3A::new(values[0], values[1], values[2]));
        Ok(())
    }

    fn face(
        &mut self,
        line: &Line<'_>,
        keyword: Token<'_>,
        tokens: Tokens<'_>,
    ) -> Result<(), MeshError> {
        self.corners.clear();
        let mut all_normals = true;
        let mut all_texcoords = true;
        for token in tokens {
            // Split `v/vt/vn` into its (offset, text) fields.
            let mut fields = [(token.off, ""); 3];
            let mut count = 0;
            let mut start = 0;
            for (i, b) in token.s.bytes().enumerate() {
                if b == b'/' {
                    if count == 2 {
                        return Err(line.error(
                            token.off + i,
                            format!(
                                "a face corner is `v`, `v/vt`, `v//vn` or `v/vt/vn`; found `{}`",
                                shown(token.s)
                            ),
                        ));
                    }
                    fields[count] = (token.off + start, &token.s[start..i]);
                    count += 1;
                    start = i + 1;
                }
            }
            fields[count] = (token.off + start, &token.s[start..]);

            let (off, text) = fields[0];
            if text.is_empty() {
                return Err(line.error(
                    off,
                    format!(
                        "a face corner starts with a vertex index; found `{}`",
                        shown(token.s)
                    ),
                ));
            }
            let v = self.index(line, off, text, Kind::Vertex)?;
            let (off, text) = fields[1];
            let t = if text.is_empty() {
                all_texcoords = false;
                None
            } else {
                Some(self.index(line, off, text, Kind::TexCoord)?)
            };
            let (off, text) = fields[2];
            let n = if text.is_empty() {
                all_normals = false;
                None
            } else {
                match self.index(line, off, text, Kind::Normal) {
                    Ok(n) => Some(n),
                    // A well-formed index to a normal the file never defines (real files do
                    // this, and other loaders accept them): the face gets smooth normals.
                    Err(e) if text.parse::<i64>().is_ok_and(|i| i != 0) => {
                        self.warnings
                            .push(|| format!("{e}; the face's normals are ignored"));
                        all_normals = false;
                        None
                    }
                    Err(e) => return Err(e),
                }
            };
            self.corners.push((v, n, t));
        }
        if self.corners.len() < 3 {
            return Err(line.error(
                keyword.off,
                format!(
                    "`f` needs at least 3 vertices, found {}",
                    self.corners.len()
                ),
            ));
        }
        let (v0, n0, t0) = self.corners[0];
        let adds = self.corners.len() - 2;
        if self.triangles.len().saturating_add(adds) > self.limits.max_triangles {
            let max = self.limits.max_triangles;
            return Err(line.error(
                keyword.off,
                format!(
                    "`f`: this face makes more than {max} triangles: expected at most {max} {}",
                    self.limits.which()
                ),
            ));
        }
        for pair in self.corners[1..].windows(2) {
            let [(v1, n1, t1), (v2, n2, t2)] = [pair[0], pair[1]];
            let n = match (all_normals, n0, n1, n2) {
                (true, Some(a), Some(b), Some(c)) => Some([a, b, c]),
                _ => None,
            };
            let t = match (all_texcoords, t0, t1, t2) {
                (true, Some(a), Some(b), Some(c)) => Some([a, b, c]),
                _ => None,
            };
            self.triangles.push(ObjTriangle {
                v: [v0, v1, v2],
                n,
                t,
                material: self.current_material,
                smoothing_group: self.smoothing_group,
            });
        }
        Ok(())
    }

    fn smoothing(
        &mut self,
        line: &Line<'_>,
        keyword: Token<'_>,
        mut tokens: Tokens<'_>,
    ) -> Result<(), MeshError> {
        const EXPECTED: &str = "`off` or a smoothing group number (0 = off)";
        if let Some(d) = &mut self.deferred {
            d.before_s.get_or_insert(self.triangles.len());
        }
        let Some(token) = tokens.next() else {
            return Err(line.error(keyword.end(), format!("`s` expects {EXPECTED}")));
        };
        self.smoothing_group = if token.s.eq_ignore_ascii_case("off") {
            0
        } else {
            token.s.parse::<u32>().map_err(|_| {
                line.error(
                    token.off,
                    format!("`s` expects {EXPECTED}; found `{}`", shown(token.s)),
                )
            })?
        };
        if let Some(extra) = tokens.next() {
            return Err(line.error(
                extra.off,
                format!(
                    "`s` takes one value; unexpected `{}` after it",
                    shown(extra.s)
                ),
            ));
        }
        Ok(())
    }

    fn usemtl(&mut self, line: &Line<'_>, keyword: Token<'_>) {
        if let Some(d) = &mut self.deferred {
            d.before_usemtl.get_or_insert(self.triangles.len());
        }
        let name = line.rest_after(keyword).s;
        if name.is_empty() {
            self.warnings.push(|| {
                line.warning("`usemtl` without a material name: the faces after it get no material")
            });
            self.current_material = None;
            return;
        }
        let id = self.usemtl_id(name, || format!("{}:{}", line.file(), line.number()));
        self.current_material = Some(id);
    }

    /// The id of `usemtl` name `name`, given on its first use (`first_use` names that line).
    fn usemtl_id(&mut self, name: &str, first_use: impl FnOnce() -> String) -> u32 {
        let next = self.usemtl_names.len() as u32;
        *self.usemtl_ids.entry(name.to_owned()).or_insert_with(|| {
            self.usemtl_names.push(UsemtlName {
                name: name.to_owned(),
                first_use: first_use(),
            });
            next
        })
    }

    fn mtllib(&mut self, line: &Line<'_>, keyword: Token<'_>) -> Result<(), MeshError> {
        if let Some(d) = &mut self.deferred {
            d.mtllibs.push(d.at);
            return Ok(());
        }
        let rest = line.rest_after(keyword);
        if rest.s.is_empty() {
            self.warnings
                .push(|| line.warning("`mtllib` without a file name skipped"));
            return Ok(());
        }
        let several = rest.s.contains(|c: char| c.is_ascii_whitespace());
        if several && self.library(line, rest)?.is_some_and(|found| found) {
            return Ok(());
        }
        let mut words = line.tokens();
        words.next(); // the keyword
        for word in words {
            if self.library(line, word)? == Some(false) {
                self.warnings.push(|| {
                    line.warning(&format!(
                        "material library `{}` not found (or unreadable); its materials are \
                         not available",
                        shown(word.s)
                    ))
                });
            }
        }
        Ok(())
    }

    /// Reads library `word` of `mtllib` line `line` the first time it is named: `Some(found)`
    /// then, `None` when it was named before (and so was read, or warned about, already).
    ///
    /// A file whose first statement is not `newmtl`, or that holds a NUL byte, is not a
    /// material library: that is an error at the `mtllib` statement, which quotes the
    /// statement and never the file's text (`mtllib /etc/shadow` must not print a line of it).
    fn library(&mut self, line: &Line<'_>, word: Token<'_>) -> Result<Option<bool>, MeshError> {
        let name = word.s;
        if let Some(&found) = self.libraries.get(name) {
            return Ok(if found { Some(true) } else { None });
        }
        let found = match (self.loader)(name) {
            Some((display, text)) => {
                if !looks_like_mtl(&text) {
                    return Err(line.error(
                        word.off,
                        format!(
                            "`mtllib {}`: {} is not a material library (its first statement \
                             is not `newmtl`, or it is not text): expected an MTL file",
                            shown(name),
                            shown(&display)
                        ),
                    ));
                }
                let (materials, warnings) = parse_mtl_with_warnings(&display, &text)?;
                self.materials.extend(materials);
                self.warnings.extend(warnings);
                true
            }
            None => false,
        };
        self.libraries.insert(name.to_owned(), found);
        Ok(Some(found))
    }

    fn finish(mut self) -> ObjModel {
        let mut by_name: HashMap<&str, u32> = HashMap::new();
        for (i, m) in self.materials.iter().enumerate() {
            match by_name.entry(m.name.as_str()) {
                Entry::Vacant(e) => {
                    e.insert(i as u32);
                }
                Entry::Occupied(e) => {
                    let first = &self.materials[*e.get() as usize];
                    self.warnings.push(|| {
                        format!(
                            "{}:{}: material `{}` is defined again; the first definition \
                             ({}:{}) is used",
                            m.file,
                            m.line,
                            shown(&m.name),
                            first.file,
                            first.line
                        )
                    });
                }
            }
        }
        let resolved: Vec<Option<u32>> = self
            .usemtl_names
            .iter()
            .map(|u| {
                let found = by_name.get(u.name.as_str()).copied();
                if found.is_none() {
                    self.warnings.push(|| {
                        format!(
                            "{}: `usemtl {}`: no material library defines this material; its \
                             faces get no material",
                            u.first_use,
                            shown(&u.name)
                        )
                    });
                }
                found
            })
            .collect();
        // Without a `usemtl` no triangle has an id to resolve (a pass over a large model's
        // triangles on one thread, saved).
        if !resolved.is_empty() {
            for t in &mut self.triangles {
                t.material = t.material.and_then(|id| resolved[id as usize]);
            }
        }
        ObjModel {
            positions: self.positions,
            normals: self.normals,
            texcoords: self.texcoords,
            triangles: self.triangles,
            materials: self.materials,
            warnings: self.warnings.finish(),
        }
    }
}

/// Reads between `min` and `N` numbers after `keyword`; the missing ones are 0.
fn numbers<const N: usize>(
    line: &Line<'_>,
    keyword: Token<'_>,
    tokens: Tokens<'_>,
    min: usize,
    expected: &str,
) -> Result<[f32; N], MeshError> {
    let mut values = [0.0f32; N];
    let mut count = 0;
    for token in tokens {
        if count == N {
            return Err(line.error(
                token.off,
                format!(
                    "`{}` takes {expected}; unexpected `{}`",
                    keyword.s,
                    shown(token.s)
                ),
            ));
        }
        values[count] = parse_f32(line, token, keyword.s)?;
        count += 1;
    }
    if count < min {
        return Err(line.error(
            keyword.off,
            format!("`{}` takes {expected}; found {count}", keyword.s),
        ));
    }
    Ok(values)
}

/// An optionally signed decimal integer; `None` if `s` is not one. Values too large for `i64`
/// saturate (they are out of range for any file anyway).
fn parse_index(s: &str) -> Option<i64> {
    let (negative, digits) = match s.as_bytes().first()? {
        b'-' => (true, &s[1..]),
        b'+' => (false, &s[1..]),
        _ => (false, s),
    };
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let mut value: i64 = 0;
    for b in digits.bytes() {
        value = value.saturating_mul(10).saturating_add(i64::from(b - b'0'));
    }
    Some(if negative { -value } else { value })
}

/// The 0-based index that face index `text` (at byte `off`, read as `value` by
/// [`parse_index`]) refers to, given that `count` elements of `kind` are defined so far.
fn resolve(
    line: &Line<'_>,
    off: usize,
    text: &str,
    value: Option<i64>,
    count: usize,
    kind: Kind,
) -> Result<u32, MeshError> {
    let Some(value) = value else {
        return Err(line.error(
            off,
            format!(
                "`f`: expected a {} index (a nonzero integer), found `{}`",
                kind.one(),
                shown(text)
            ),
        ));
    };
    const RULE: &str = "indices are 1-based; negative indices count back from the last";
    if value == 0 {
        return Err(line.error(
            off,
            format!(
                "`f` refers to {} 0, but there is no {} 0 ({RULE} {})",
                kind.one(),
                kind.one(),
                kind.one()
            ),
        ));
    }
    let index = if value > 0 {
        usize::try_from(value - 1).ok().filter(|&i| i < count)
    } else {
        usize::try_from(value.unsigned_abs())
            .ok()
            .and_then(|back| count.checked_sub(back))
    };
    let Some(index) = index else {
        let defined = match count {
            0 => format!("no {} are defined so far", kind.many()),
            1 => format!("only 1 {} is defined so far", kind.one()),
            n => format!("only {n} {} are defined so far", kind.many()),
        };
        return Err(line.error(
            off,
            format!(
                "`f` refers to {} {value}, but {defined} ({RULE} {})",
                kind.one(),
                kind.one()
            ),
        ));
    };
    u32::try_from(index).map_err(|_| {
        line.error(
            off,
            format!(
                "`f` refers to {} {value}; at most {} {} are supported",
                kind.one(),
                u32::MAX,
                kind.many()
            ),
        )
    })
}

/// Whether `text` can be an MTL file: no NUL byte, no character U+FFFD (the mark of bytes that
/// were not UTF-8), and its first statement (past blank lines and comments) is `newmtl`.
fn looks_like_mtl(text: &str) -> bool {
    if text.contains(['\0', '\u{fffd}']) {
        return false;
    }
    let first = text
        .trim_start_matches('\u{feff}')
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'));
    match first {
        None => true, // an empty library defines nothing
        Some(l) => l.split_ascii_whitespace().next() == Some("newmtl"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ObjModel, MeshError> {
        parse_obj("t.obj", text, &mut |_| None)
    }

    fn err(text: &str) -> String {
        match parse(text) {
            Ok(_) => panic!("expected an error for {text:?}"),
            Err(e) => e.to_string(),
        }
    }

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    /// `text` read by the general path alone, every line through [`Parser::statement`]
    /// (never [`Parser::plain`]), by one reader: the reference for the plain lines' path.
    fn general(text: &str) -> Result<ObjModel, MeshError> {
        let limits = Limits {
            max_triangles: 40_000,
            ..Limits::cli()
        };
        let mut none = |_: &str| None;
        let mut parser = Parser::new(&limits, &mut none, None);
        let mut source = Source::new("t.obj", text);
        while let Some(line) = source.next_line() {
            parser.statement(&line)?;
        }
        Ok(parser.finish())
    }

    /// Files of lines that are plain or nearly so (see [`Source::plain`]): numbers in every
    /// form, overflow and underflow, signs, leading zeros, indices of ten digits, not yet
    /// defined or zero, tabs, CRLF, trailing blanks, four numbers, quads, comments, `vn`, a
    /// last line without a break, and a triangle limit reached by plain faces. Read as a
    /// whole and in parts, they give what the general path gives: the same model to the bit
    /// (as `Debug` prints it) or the same error.
    #[test]
    fn plain_lines_read_as_the_general_path_reads_them() {
        const LINES: &[&str] = &[
            "v 0 0 0",
            "v 1 2 3",
            "v\t1\t2\t3",
            "v 1 2 3 ",
            "v  .5 -0 1e-3",
            "v +1 1. 1E+03",
            "v 1e39 0 0",
            "v 1e-50 0 0",
            "v -1e38 3.4e38 -0.0",
            "v 1 2",
            "v 1 2 3 4",
            "v 1 2 3 0.5 0.5 0.5",
            "v 1 2 3\r",
            "v 1-2 3 4",
            "v 1e 2 3",
            "v - 2 3",
            "v -. 2 3",
            "v 1.5.5 2 3",
            "v 16777215 16777216 1677721.6",
            "v 123456789 1234567890 0.00000001",
            "v 0.951057 -0.309017 0.000001",
            "v 1 2 3e",
            "v 1 2 3\\",
            "v 1 2 3#c",
            "v 1 2 3 #c",
            "v 1\r2 3",
            "v 1 2 3\r\r",
            "v --1 2 3",
            "vn 0 0 1",
            "f 1 2 3",
            "f 1 2 3 ",
            "f\t3\t2\t1",
            "f 1 2 3\r",
            "f 007 2 3",
            "f 1 2 3 4",
            "f 1 2",
            "f 0 1 2",
            "f 1 2 99999",
            "f 1 2 0000000001",
            "f 1 2 1234567890",
            "f -1 -2 -3",
            "f +1 2 3",
            "f 1/1 2 3",
            "f 1//1 2//1 3//1",
            "f 1 2 3 # c",
            "f 1e2 2 3",
            "f 1 2 3\\",
            "f 1 2 3.",
            "f 1 2 3-",
            "f 1 2\t\t3\t",
            "s 1",
            "s off",
            "g x",
            "",
            "   ",
            "# only",
        ];
        let mut rng = crate::test_rng::Rng(0x0b1_7e57_0001);
        let mut pick = |n: usize| (rng.f() * n as f32) as usize;
        let mut checked = [0usize; 2];
        for round in 0..3000 {
            let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
            for _ in 0..1 + pick(12) {
                text += LINES[pick(LINES.len())];
                text.push('\n');
            }
            if round % 5 == 0 {
                text.pop(); // no break after the last line
            }
            let want = format!("{:?}", general(&text));
            let limits = Limits {
                max_triangles: 40_000,
                ..Limits::cli()
            };
            let got = format!(
                "{:?}",
                parse_obj_with_limits("t.obj", &text, &mut |_| None, &limits)
            );
            assert_eq!(got, want, "{text:?}");
            checked[usize::from(want.starts_with("Ok"))] += 1;
        }
        // Both outcomes were seen often.
        assert!(checked.iter().all(|&n| n > 300), "{checked:?}");
        // A file of 3 MB (read in parts) and the triangle limit reached by plain faces.
        let mut text = String::new();
        for i in 0..60_000 {
            text += &format!("v {} {}.5 -{}e-3\n", i % 17, i % 101, i);
        }
        for i in 0..60_000 {
            let a = 1 + (i * 7) % 60_000;
            text += &format!("f {a} {} {}\n", 1 + (a % 59_999), 1 + ((a + 5) % 59_998));
        }
        assert!(text.len() > 2 * parallel::MIN_PART);
        let limits = Limits {
            max_triangles: 40_000,
            ..Limits::cli()
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let in_parts = |text: &str| {
            let got = pool.install(|| parse_obj_with_limits("t.obj", text, &mut |_| None, &limits));
            assert_eq!(format!("{got:?}"), format!("{:?}", general(text)));
            got
        };
        let got = in_parts(&text);
        assert!(got
            .unwrap_err()
            .to_string()
            .contains("more than 40000 triangles"));
        let whole: String = text
            .lines()
            .take(100_000)
            .map(|l| format!("{l}\n"))
            .collect();
        assert_eq!(in_parts(&whole).unwrap().triangles.len(), 40_000);
    }

    /// The shortcut for plain decimals reads every string as `str::parse::<f32>` does, to
    /// the bit (a correctly rounded reading, and the shortcut's one rounding): 300,000 random
    /// strings of signs, digits and points up to 11 long (valid, invalid, too long, m over
    /// 2²⁴), every m below 2²⁴ with six decimals in steps of 97, and the edge cases by name.
    #[test]
    fn the_decimal_shortcut_reads_as_parse_does() {
        let same = |t: &str| {
            let want = t.parse::<f32>().ok().map(f32::to_bits);
            let line = format!("{t}\n");
            let got = PlainLine { text: &line, at: 0 }.number();
            assert_eq!(got.map(f32::to_bits), want, "{t:?}");
        };
        for t in [
            "0",
            "-0",
            "-0.000000",
            "1.",
            ".5",
            "-.5",
            ".",
            "-",
            "",
            "--1",
            "1.2.3",
            "+1",
            "1e3",
            "16777215",
            "16777216",
            "16777217",
            "1677721.7",
            "0.16777217",
            "123456789",
            "1234567890",
            "0.1",
            "0.2",
            "0.3",
            "99999999",
            "9.9999999",
            "0.00000001",
        ] {
            same(t);
        }
        let mut s = 7u32;
        let mut next = |n: u32| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (s >> 8) % n
        };
        for _ in 0..300_000 {
            let len = 1 + next(11);
            let t: String = (0..len)
                .map(|i| match next(14) {
                    0 if i == 0 => '-',
                    0 | 1 => '.',
                    d => char::from(b'0' + (d - 2).min(9) as u8),
                })
                .collect();
            same(&t);
        }
        for m in (0..1u32 << 24).step_by(97) {
            same(&format!("{}.{:06}", m / 1_000_000, m % 1_000_000));
        }
    }

    #[test]
    fn numbers_in_every_accepted_form() {
        let m =
            parse("v .5 1. +1\nv 1e-5 1E+03 -0\nv 1.5e002 7e-003 1e-40\nv 1e-300 -1e-300 5e-310\n")
                .unwrap();
        assert_eq!(m.positions[0], Vec3A::new(0.5, 1.0, 1.0));
        assert_eq!(m.positions[1], Vec3A::new(1e-5, 1000.0, 0.0));
        assert!(m.positions[1].z.is_sign_negative());
        assert_eq!(m.positions[2].x, 150.0);
        assert_eq!(m.positions[2].y, 0.007);
        assert!(m.positions[2].z > 0.0 && m.positions[2].z < f32::MIN_POSITIVE); // subnormal
        assert_eq!(m.positions[3], Vec3A::ZERO);
    }

    #[test]
    fn non_finite_and_malformed_numbers_are_errors_with_their_column() {
        assert_eq!(
            err("v 0 0 0\nv 1 1e39 0\n"),
            "t.obj:2:5: `v`: `1e39` is too large for a 32-bit float (the largest is about 3.4e38)"
        );
        assert_eq!(
            err("v nan 0 0"),
            "t.obj:1:3: `v`: `nan` is not a finite number (NaN and infinity are not allowed)"
        );
        assert!(err("vn 0 -inf 0").starts_with("t.obj:1:6: `vn`: `-inf` is not a finite"));
        assert!(err("v 1 2 Infinity").starts_with("t.obj:1:7: `v`: `Infinity` is not a finite"));
        assert_eq!(
            err("v 1.#IND 0 0"),
            "t.obj:1:3: `v`: expected a number, found `1.#IND`"
        );
        assert!(err("vt 0x10").contains("expected a number, found `0x10`"));
        assert!(err("v 1 2 3e").contains("found `3e`"));
    }

    #[test]
    fn vertex_forms_and_counts() {
        let m = parse("v 1 2 3 0.5\nv 1 2 3 0.1 0.2 0.3\nvt 0.5\nvt 1 2\nvt 1 2 3\n").unwrap();
        assert_eq!(m.positions, [Vec3A::new(1.0, 2.0, 3.0); 2]);
        assert!(err("v 1 2").starts_with("t.obj:1:1: `v` takes 3 numbers (x y z)"));
        assert!(err("v 1 2 3 4 5").ends_with("found 5"));
        assert!(err("v 1 2 3 4 5 6 7").starts_with("t.obj:1:15: `v` takes"));
        assert!(err("vt").starts_with("t.obj:1:1: `vt` takes 1 to 3 numbers"));
        assert!(err("vt 1 2 3 4").starts_with("t.obj:1:10: `vt` takes 1 to 3 numbers"));
        assert!(err("vn 1 2").starts_with("t.obj:1:1: `vn` takes 3 numbers"));
        assert!(err("vn 1 2 3 4").starts_with("t.obj:1:10: `vn` takes 3 numbers"));
    }

    #[test]
    fn face_forms_mixed_and_negative() {
        let text = format!(
            "{SQUARE}vt 0 0\nvt 1 0\nvn 0 0 1\nvn 0 0 2\n\
             f 1 2 3\nf 1/1 2/2 3/1\nf 1//1 2//2 3//1 4//2\nf 1/1/1 2/2/2 3/2/1\n\
             f 1/1/1 2/2 3//2\nf -4/-2/-2 -3/-1/-1 -1//-1\nf 1/ 2// 3\n"
        );
        let m = parse(&text).unwrap();
        let t = &m.triangles;
        assert_eq!(t.len(), 8);
        assert_eq!((t[0].v, t[0].n), ([0, 1, 2], None));
        assert_eq!(t[1].n, None);
        assert_eq!((t[2].v, t[2].n), ([0, 1, 2], Some([0, 1, 0])));
        assert_eq!((t[3].v, t[3].n), ([0, 2, 3], Some([0, 0, 1])));
        assert_eq!(t[4].n, Some([0, 1, 0]));
        assert_eq!(t[5].n, None, "normals only when every corner has one");
        assert_eq!((t[6].v, t[6].n), ([0, 1, 3], Some([0, 1, 1])));
        assert_eq!((t[7].v, t[7].n), ([0, 1, 2], None));
        assert!(t
            .iter()
            .all(|t| t.material.is_none() && t.smoothing_group == 0));
    }

    #[test]
    fn polygons_fan_and_degenerate_faces_are_kept() {
        let m = parse(&format!("{SQUARE}v 2 2 2\nf 1 2 3 4 5\nf 1 1 2\nf 2 2 2\n")).unwrap();
        let v: Vec<_> = m.triangles.iter().map(|t| t.v).collect();
        assert_eq!(v, [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 0, 1], [1, 1, 1]]);
    }

    #[test]
    fn bad_indices_name_their_column() {
        let cube8 = "v 0 0 0\n".repeat(8);
        assert_eq!(
            err(&format!("{cube8}f 1 2 9\n")),
            "t.obj:9:7: `f` refers to vertex 9, but only 8 vertices are defined so far \
             (indices are 1-based; negative indices count back from the last vertex)"
        );
        assert_eq!(
            err(&format!("{cube8}f 1 2 -9\n")),
            "t.obj:9:7: `f` refers to vertex -9, but only 8 vertices are defined so far \
             (indices are 1-based; negative indices count back from the last vertex)"
        );
        assert_eq!(
            err("v 0 0 0\nf 0 1 1"),
            "t.obj:2:3: `f` refers to vertex 0, but there is no vertex 0 (indices are 1-based; \
             negative indices count back from the last vertex)"
        );
        assert!(err(&format!("{SQUARE}f 1/1 2 3")).starts_with(
            "t.obj:5:5: `f` refers to texture coordinate 1, but no texture coordinates are defined"
        ));
        // An undefined normal is a warning (the face loses its normals), not an error.
        let mut no_mtl = |_: &str| None;
        let m = parse_obj(
            "t.obj",
            &format!("{SQUARE}vn 0 0 1\nf 1//1 2//2 3//1"),
            &mut no_mtl,
        )
        .unwrap();
        assert_eq!(m.triangles.last().unwrap().n, None);
        assert!(m.warnings.iter().any(|w| w.starts_with(
            "t.obj:6:11: `f` refers to normal 2, but only 1 normal is defined so far"
        )));
        assert!(err(&format!("{SQUARE}f 1 2 x"))
            .starts_with("t.obj:5:7: `f`: expected a vertex index (a nonzero integer), found `x`"));
        assert!(err(&format!("{SQUARE}f 1 2 3.0")).contains("found `3.0`"));
        assert!(err(&format!("{SQUARE}f 1 2 /3"))
            .starts_with("t.obj:5:7: a face corner starts with a vertex index; found `/3`"));
        assert!(err(&format!("{SQUARE}f 1 2 3/1/1/1")).starts_with("t.obj:5:12: a face corner is"));
        assert!(err(&format!("{SQUARE}f 1 2 99999999999999999999999"))
            .contains("vertex 9223372036854775807, but only 4 vertices"));
        assert_eq!(
            err(&format!("{SQUARE}f 1 2")),
            "t.obj:5:1: `f` needs at least 3 vertices, found 2"
        );
        assert_eq!(
            err("f"),
            "t.obj:1:1: `f` needs at least 3 vertices, found 0"
        );
    }

    #[test]
    fn indices_refer_to_what_is_defined_so_far() {
        // A later vertex cannot be used before it is defined.
        assert!(err("v 0 0 0\nv 0 0 0\nf 1 2 3\nv 0 0 0\n").starts_with("t.obj:3:7:"));
        let m = parse("v 0 0 0\nv 0 0 0\nv 0 0 0\nf -3 -2 -1\nv 1 1 1\nf -3 -2 -1\n").unwrap();
        assert_eq!(m.triangles[0].v, [0, 1, 2]);
        assert_eq!(m.triangles[1].v, [1, 2, 3]);
    }

    #[test]
    fn smoothing_groups() {
        let m = parse(&format!(
            "{SQUARE}f 1 2 3\ns 4\nf 1 2 3\ns off\nf 1 2 3\ns 7\nf 1 2 3\ns 0\nf 1 2 3\nS 1\n"
        ))
        .unwrap();
        let s: Vec<_> = m.triangles.iter().map(|t| t.smoothing_group).collect();
        assert_eq!(s, [0, 4, 0, 7, 0]);
        assert_eq!(m.warnings, ["t.obj:14: unknown statement `S` skipped"]);
        assert!(err("s").starts_with("t.obj:1:2: `s` expects `off` or a smoothing group number"));
        assert!(err("s on").starts_with("t.obj:1:3: `s` expects `off`"));
        assert!(err("s -1").contains("found `-1`"));
        assert!(err("s 1 2").starts_with("t.obj:1:5: `s` takes one value"));
    }

    fn libraries(name: &str) -> Option<(String, String)> {
        let text = match name {
            "a.mtl" => "newmtl red\nKd 1 0 0\nnewmtl green\nKd 0 1 0\n",
            "b.mtl" => "newmtl blue\nKd 0 0 1\nnewmtl red\nKd 0.5 0 0\n",
            "my materials.mtl" => "newmtl my gold\nKd 1 0.8 0\n",
            "broken.mtl" => "newmtl x\nKd 1 1\n",
            _ => return None,
        };
        Some((format!("lib/{name}"), text.to_owned()))
    }

    #[test]
    fn materials_from_several_libraries_and_usemtl_anywhere() {
        let text = format!(
            "{SQUARE}usemtl blue\nf 1 2 3\nmtllib a.mtl missing.mtl\nmtllib b.mtl a.mtl\n\
             f 1 2 3\nusemtl  red \nf 1 2 3\nusemtl nothing\nf 1 2 3\nusemtl\nf 1 2 3\n\
             usemtl green\nf 1 2 3\nmtllib missing.mtl\n"
        );
        let mut asked = Vec::new();
        let m = parse_obj("t.obj", &text, &mut |name| {
            asked.push(name.to_owned());
            libraries(name)
        })
        .unwrap();
        // A line with several words is first tried as one name (names may contain spaces);
        // after that each name is asked for once.
        assert_eq!(
            asked,
            [
                "a.mtl missing.mtl",
                "a.mtl",
                "missing.mtl",
                "b.mtl a.mtl",
                "b.mtl"
            ]
        );
        let names: Vec<_> = m.materials.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["red", "green", "blue", "red"]);
        let mats: Vec<_> = m.triangles.iter().map(|t| t.material).collect();
        // `usemtl blue` before its library is read still finds it; the first `red` wins.
        assert_eq!(mats, [Some(2), Some(2), Some(0), None, None, Some(1)]);
        assert_eq!(
            m.warnings,
            [
                "t.obj:7: material library `missing.mtl` not found (or unreadable); its \
                 materials are not available",
                "t.obj:14: `usemtl` without a material name: the faces after it get no material",
                "lib/b.mtl:3: material `red` is defined again; the first definition \
                 (lib/a.mtl:1) is used",
                "t.obj:12: `usemtl nothing`: no material library defines this material; its \
                 faces get no material",
            ]
        );
    }

    #[test]
    fn library_names_with_spaces() {
        let m = parse_obj(
            "t.obj",
            &format!("mtllib my materials.mtl\n{SQUARE}usemtl my gold\nf 1 2 3\n"),
            &mut libraries,
        )
        .unwrap();
        assert_eq!(m.materials[0].name, "my gold");
        assert_eq!(m.triangles[0].material, Some(0));
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }

    #[test]
    fn issue_24_a_foreign_file_named_by_mtllib_is_not_quoted() {
        for secret in [
            "root:$6$hunter2:19000:0:99999:7:::\n",
            "SHELL=/bin/bash\0HOME=/root\0TOKEN=hunter2\0",
            "newmtl\0hunter2\n",
            "\u{fffd}hunter2\n",
        ] {
            let e = parse_obj("t.obj", "v 0 0 0\nmtllib  /etc/shadow\n", &mut |_| {
                Some(("/etc/shadow".to_owned(), secret.to_owned()))
            })
            .unwrap_err()
            .to_string();
            assert_eq!(
                e,
                "t.obj:2:9: `mtllib /etc/shadow`: /etc/shadow is not a material library (its \
                 first statement is not `newmtl`, or it is not text): expected an MTL file"
            );
            assert!(!e.contains("hunter2"));
        }
        // Comments and blank lines before the first `newmtl` are an MTL file's own.
        let ok = parse_obj("t.obj", "mtllib a.mtl\n", &mut |_| {
            Some((
                "a.mtl".to_owned(),
                "# made by hand\n\nnewmtl m\nKd 1 0 0\n".to_owned(),
            ))
        });
        assert!(ok.is_ok());
    }

    #[test]
    fn errors_in_a_library_name_the_library() {
        let e = parse_obj("t.obj", "mtllib broken.mtl\n", &mut libraries).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("lib/broken.mtl:2:7: `Kd` expects a colour"),
            "{e}"
        );
    }

    #[test]
    fn skipped_statements_warn() {
        let m = parse(&format!(
            "{SQUARE}l 1 2\np 1\nvp 0.5\ncurv 0 1 1 2\nfoo bar\no thing\ng a b\ng\no\nf 1 2 3\n"
        ))
        .unwrap();
        assert_eq!(m.triangles.len(), 1);
        assert_eq!(
            m.warnings,
            [
                "t.obj:5: `l` (line primitive) skipped: only faces are loaded",
                "t.obj:6: `p` (point primitive) skipped: only faces are loaded",
                "t.obj:7: `vp` is not supported; statement skipped",
                "t.obj:8: `curv` is not supported; statement skipped",
                "t.obj:9: unknown statement `foo` skipped",
            ]
        );
    }

    #[test]
    fn warnings_are_capped() {
        let m = parse(&"x\n".repeat(5000)).unwrap();
        assert_eq!(m.warnings.len(), 1001);
        assert_eq!(
            m.warnings[1000],
            "4000 more warnings not shown (only the first 1000 are kept)"
        );
    }

    #[test]
    fn layout_comments_crlf_bom_continuation() {
        let text = "\u{feff}# c\r\n\r\n   \t\r\n  v 0 0 0 # trailing\r\n\tv 1 0 0\r\nv 1 \\\r\n 1 \\\n0\nf 1 2 3#not a comment\n";
        let e = parse(text).unwrap_err();
        // The `#` glued to `3` is part of the token; the error points into line 9.
        assert_eq!(
            e.to_string(),
            "t.obj:9:7: `f`: expected a vertex index (a nonzero integer), found `3#not`"
        );
        let m = parse(&text.replace("3#not", "3 #not")).unwrap();
        assert_eq!(m.positions[2], Vec3A::new(1.0, 1.0, 0.0));
        assert_eq!(m.triangles.len(), 1);
        // Columns count characters, after the BOM, on the physical line of the token.
        assert_eq!(err("\u{feff}v x 0 0").split(": ").next(), Some("t.obj:1:3"));
        assert_eq!(err("v 1 \\\n  2 nan").split(": ").next(), Some("t.obj:2:5"));
        assert_eq!(
            err("v 1 \\\n  2 \\\n\n").split(": ").next(),
            Some("t.obj:1:1")
        );
        assert_eq!(
            err("o é\u{301}ö\nvt ä ö").split(": ").next(),
            Some("t.obj:2:4")
        );
        // A comment line does not continue, even if it ends with a backslash.
        assert_eq!(
            parse("# C:\\models\\\nv 1 2 3\n").unwrap().positions.len(),
            1
        );
        // A backslash not at the end is part of its token.
        assert!(err("v 1 2 3\\4").contains("found `3\\4`"));
    }

    #[test]
    fn hostile_input_is_linear() {
        // One face with 200 000 corners, a 200 000-line continued line, a 1 MB token.
        let mut text = "v 0 0 0\n".to_owned();
        text.push('f');
        text.push_str(&" 1".repeat(200_000));
        text.push('\n');
        assert_eq!(parse(&text).unwrap().triangles.len(), 199_998);
        let e = err(&format!("v 1 {}x", "\\\n".repeat(200_000)));
        assert!(
            e.starts_with("t.obj:200001:1: `v`: expected a number, found `x`"),
            "{e}"
        );
        let e = err(&format!("v {}", "9".repeat(1 << 20)));
        assert!(e.starts_with("t.obj:1:3: `v`: `9999"), "{e}");
        assert!(e.len() < 200, "long tokens are shortened in messages");
        assert!(err(&format!("f{}", " 1".repeat(100_000))).starts_with("t.obj:1:3: `f` refers"));
        let m = parse(&"mtllib a b c d e f g\n".repeat(10_000)).unwrap();
        assert_eq!(m.warnings.len(), 7);
    }

    #[test]
    fn load_obj_reports_io_errors_with_the_path() {
        let e = load_obj(Path::new("/nonexistent/dir/x.obj")).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/nonexistent/dir/x.obj: cannot read: "),
            "{e}"
        );
        assert!(matches!(e, MeshError::Io { .. }));
    }
}

/// Reading a large OBJ file in parts, in parallel, with exactly the result of one reader of
/// the whole file (the same model, warnings and errors), or not at all.
///
/// The text is cut after line breaks into parts of at least [`parallel::MIN_PART`] bytes
/// (never after a line that holds a backslash, so no continued line is cut), whose first line
/// numbers are counted first. Each part is read by the one [`Parser`] on its own, deferring
/// what it cannot know ([`Deferred`]): how many elements earlier parts define (its positive
/// indices past its own are checked once they are counted), the material and smoothing group
/// it starts with, and its `mtllib` statements (read in order when the parts are joined, so
/// material libraries are read once each and in file order). Whatever one reader of the whole
/// file would report — an error, a warning, a negative index, an index past what is defined,
/// more triangles than the limit — sends the file to that reader instead, which then reports
/// it: so the parts only ever give the result of a file that reads cleanly.
mod parallel {
    use super::*;
    use rayon::prelude::*;

    /// Parts are at least this long (and a file shorter than two is read whole).
    pub(super) const MIN_PART: usize = 1 << 20;

    /// A part read on its own.
    struct Part<'t> {
        text: &'t str,
        positions: Vec<Vec3A>,
        normals: Vec<Vec3A>,
        texcoords: Vec<Vec2>,
        triangles: Vec<ObjTriangle>,
        usemtl_names: Vec<UsemtlName>,
        current_material: Option<u32>,
        smoothing_group: u32,
        deferred: Deferred,
    }

    /// Where the parts start: after a line break, never after a line holding a backslash.
    fn cuts(text: &str, parts: usize) -> Vec<usize> {
        let bytes = text.as_bytes();
        let mut cuts = vec![0];
        let step = (text.len() / parts).max(MIN_PART);
        let mut at = step;
        while at < bytes.len() {
            // The end of the line `at` falls in, then of the next ones until one is plain.
            let mut line_start = bytes[..at]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
            let cut = loop {
                let Some(end) = bytes[at..].iter().position(|&b| b == b'\n') else {
                    break None;
                };
                let end = at + end;
                if !bytes[line_start..end].contains(&b'\\') {
                    break Some(end + 1);
                }
                line_start = end + 1;
                at = end + 1;
            };
            match cut {
                Some(c) if c < bytes.len() && text.len() - c >= MIN_PART / 2 => {
                    cuts.push(c);
                    at = c + step;
                }
                _ => break,
            }
        }
        cuts
    }

    /// Read `text` (a part starting at physical line `first_line`) on its own; `None` when
    /// it has an error or a warning, or defers to one reader of the whole file.
    fn read<'t>(
        file: &'t str,
        text: &'t str,
        first_line: usize,
        limits: &Limits,
        first: bool,
    ) -> Option<Part<'t>> {
        let mut no_libraries = |_: &str| None;
        let mut parser = Parser::new(limits, &mut no_libraries, Some(Deferred::default()));
        let mut source = if first {
            Source::new(file, text)
        } else {
            Source::starting_at(file, text, first_line)
        };
        loop {
            if source.plain(|line| parser.plain(line)) {
                continue;
            }
            let at = source.position(text);
            let Some(line) = source.next_line() else {
                break;
            };
            if let Some(d) = &mut parser.deferred {
                d.at = at;
            }
            parser.statement(&line).ok()?;
        }
        if !parser.warnings.is_empty() {
            return None;
        }
        let deferred = parser.deferred.take()?;
        Some(Part {
            text,
            positions: parser.positions,
            normals: parser.normals,
            texcoords: parser.texcoords,
            triangles: parser.triangles,
            usemtl_names: parser.usemtl_names,
            current_material: parser.current_material,
            smoothing_group: parser.smoothing_group,
            deferred,
        })
    }

    /// The model of `text` read in parts, or `None` where one reader of the whole file must
    /// read it (a small file, one thread, or anything [`read`] defers).
    pub(super) fn parse(
        file: &str,
        text: &str,
        loader: &mut dyn FnMut(&str) -> Option<(String, String)>,
        limits: &Limits,
    ) -> Option<Result<ObjModel, MeshError>> {
        let threads = rayon::current_num_threads();
        if threads < 2 || text.len() < 2 * MIN_PART {
            return None;
        }
        let cuts = cuts(text, 2 * threads);
        if cuts.len() < 2 {
            return None;
        }
        let ranges: Vec<(usize, usize)> = cuts
            .iter()
            .zip(cuts.iter().skip(1).chain([&text.len()]))
            .map(|(&a, &b)| (a, b))
            .collect();
        // Each part's first physical line: 1 + the line breaks before it.
        let breaks: Vec<usize> = ranges
            .par_iter()
            .map(|&(a, b)| {
                // Counted as byte sums over runs of 255 (which cannot overflow a byte): the
                // compiler makes those wide compares and adds, ten times faster than counting
                // byte by byte, which was a tenth of the parse.
                text.as_bytes()[a..b]
                    .chunks(255)
                    .map(|run| usize::from(run.iter().map(|&c| u8::from(c == b'\n')).sum::<u8>()))
                    .sum::<usize>()
            })
            .collect();
        let firsts: Vec<usize> = breaks
            .iter()
            .scan(1, |line, &n| {
                let first = *line;
                *line += n;
                Some(first)
            })
            .collect();
        let mut parts: Vec<Part<'_>> = ranges
            .par_iter()
            .zip(&firsts)
            .enumerate()
            .map(|(i, (&(a, b), &first))| read(file, &text[a..b], first, limits, i == 0))
            .collect::<Option<_>>()?;
        // Every deferred index valid, and the triangle limit kept, before anything is joined.
        let mut defined = [0usize; 3];
        let mut triangles = 0usize;
        for p in &parts {
            if (0..3).any(|k| p.deferred.need[k] > defined[k]) {
                return None;
            }
            defined[0] += p.positions.len();
            defined[1] += p.texcoords.len();
            defined[2] += p.normals.len();
            triangles += p.triangles.len();
        }
        if triangles > limits.max_triangles {
            return None;
        }
        // File order first, part by part: the libraries, the material ids and the state each
        // part's first triangles carry over. Then the lists are copied into place in parallel
        // (one thread's copy of every triangle was a fifth of a large file's reading).
        let mut whole = Parser::new(limits, loader, None);
        let mut carried = Vec::with_capacity(parts.len());
        for p in &mut parts {
            // The part's material libraries, in order: the only statements left that may warn
            // or fail, so in file order the first failure is the file's first error.
            for &(off, line) in &p.deferred.mtllibs {
                let mut source = Source::starting_at(file, &p.text[off..], line);
                let line = source.next_line().expect("the mtllib line read before");
                let keyword = line.tokens().next().expect("its keyword");
                if let Err(e) = whole.mtllib(&line, keyword) {
                    return Some(Err(e));
                }
            }
            let ids: Vec<u32> = std::mem::take(&mut p.usemtl_names)
                .into_iter()
                .map(|u| whole.usemtl_id(&u.name, || u.first_use))
                .collect();
            let (material, smoothing_group) = (whole.current_material, whole.smoothing_group);
            if p.deferred.before_usemtl.is_some() {
                whole.current_material = p.current_material.map(|l| ids[l as usize]);
            }
            if p.deferred.before_s.is_some() {
                whole.smoothing_group = p.smoothing_group;
            }
            carried.push(Carried {
                before_usemtl: p.deferred.before_usemtl.unwrap_or(p.triangles.len()),
                before_s: p.deferred.before_s.unwrap_or(p.triangles.len()),
                material,
                smoothing_group,
                ids,
            });
        }
        whole.positions = concat(&parts, |p| &p.positions, |_, _, &v| v);
        whole.texcoords = concat(&parts, |p| &p.texcoords, |_, _, &v| v);
        whole.normals = concat(&parts, |p| &p.normals, |_, _, &v| v);
        whole.triangles = concat(
            &parts,
            |p| &p.triangles,
            |part, i, &t| {
                let c = &carried[part];
                ObjTriangle {
                    material: if i < c.before_usemtl {
                        c.material
                    } else {
                        t.material.map(|l| c.ids[l as usize])
                    },
                    smoothing_group: if i < c.before_s {
                        c.smoothing_group
                    } else {
                        t.smoothing_group
                    },
                    ..t
                }
            },
        );
        Some(Ok(whole.finish()))
    }

    /// What a part's triangles take from the parts before it: the material and smoothing
    /// group in force where it starts (for those before its first `usemtl` and `s`), and the
    /// file's ids of its own `usemtl` names.
    struct Carried {
        before_usemtl: usize,
        before_s: usize,
        material: Option<u32>,
        smoothing_group: u32,
        ids: Vec<u32>,
    }

    /// The parts' lists (`list` of each) one after another, each element passed through
    /// `f(part, index in the part, element)`, copied in parallel straight into place.
    fn concat<'t, T: Sync, U: Send>(
        parts: &[Part<'t>],
        list: impl for<'a> Fn(&'a Part<'t>) -> &'a Vec<T> + Sync,
        f: impl Fn(usize, usize, &T) -> U + Sync,
    ) -> Vec<U> {
        let mut starts = Vec::with_capacity(parts.len() + 1);
        starts.push(0);
        for p in parts {
            starts.push(starts.last().copied().unwrap_or(0) + list(p).len());
        }
        let total = starts[parts.len()];
        (0..total)
            .into_par_iter()
            .map(|i| {
                let part = starts.partition_point(|&s| s <= i) - 1;
                let at = i - starts[part];
                f(part, at, &list(&parts[part])[at])
            })
            .collect()
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        /// A file of about 3 MB that reads cleanly and uses every statement the parts defer: a
        /// byte order mark, material libraries at the start and in the middle, `usemtl` and `s`
        /// that carry over part boundaries, every corner form, comments, CRLF line ends and
        /// continued lines.
        fn big_obj() -> String {
            let mut t = String::from("\u{feff}mtllib a.mtl\n# a comment\n");
            let mut v = 0;
            for i in 0..40_000 {
                t += &format!(
                    "v {} {}.5 -{i}e-3\r\nvt 0.{i} 0.5\nvn 0 0 1\n",
                    i % 97,
                    i % 13
                );
                v += 1;
                if v >= 3 {
                    match i % 5 {
                        0 => t += &format!("f {} {} {}\n", v - 2, v - 1, v),
                        1 => {
                            t += &format!("f {}/{} {}/{} {}/{}\n", v - 2, v - 2, v - 1, v - 1, v, v)
                        }
                        2 => {
                            t +=
                                &format!("f {}//{} {}//{} \\\n  {}//{}\n", v - 2, v, v - 1, v, v, v)
                        }
                        3 => {
                            t += &format!(
                                "f {}/{}/{} {}/{}/{} {}/{}/{} 1/1/1\n",
                                v - 2,
                                1,
                                2,
                                v - 1,
                                2,
                                3,
                                v,
                                3,
                                1
                            )
                        }
                        _ => t += &format!("f 1 {} {} # back to the first vertex\n", v - 1, v),
                    }
                }
                if i % 7_001 == 0 {
                    t += &format!("usemtl m{}\n", i % 3);
                }
                if i % 9_001 == 0 {
                    t += &format!("s {}\n", i % 4);
                }
                if i == 20_000 {
                    t += "mtllib b.mtl\ng middle\n";
                }
            }
            t
        }

        fn libraries(name: &str) -> Option<(String, String)> {
            match name {
                "a.mtl" => Some((
                    name.into(),
                    "newmtl m0\nKd 1 0 0\nnewmtl m1\nKd 0 1 0\n".into(),
                )),
                "b.mtl" => Some((
                    name.into(),
                    "newmtl m2\nKd 0 0 1\nnewmtl m0\nKd 1 1 1\n".into(),
                )),
                _ => None,
            }
        }

        /// `f` run in a pool of `threads` threads.
        fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(f)
        }

        /// The file read by one reader (a pool of one thread) and in parts (four threads).
        fn both(text: &str) -> [Result<ObjModel, MeshError>; 2] {
            [1, 4].map(|threads| {
                let mut calls = Vec::new();
                let model = in_pool(threads, || {
                    parse_obj("big.obj", text, &mut |n| {
                        calls.push(n.to_owned());
                        libraries(n)
                    })
                });
                // Each library is asked for once, in file order, whichever way the file is read.
                assert_eq!(calls, ["a.mtl", "b.mtl"], "{threads} threads");
                model
            })
        }

        #[test]
        fn a_large_file_read_in_parts_is_the_file_read_whole() {
            let text = big_obj();
            assert!(text.len() > 2 * parallel::MIN_PART);
            // The parts are really used for it (not sent back to one reader).
            let parts = in_pool(4, || {
                parallel::parse("big.obj", &text, &mut libraries, &Limits::cli())
            });
            assert!(matches!(parts, Some(Ok(_))));
            let [one, four] = both(&text);
            let (one, four) = (one.unwrap(), four.unwrap());
            assert_eq!(one.triangles.len(), 39_998 + 8_000);
            assert!(one.triangles.iter().any(|t| t.smoothing_group == 3));
            // m0 is defined twice (a warning), m1 and m2 once.
            assert_eq!(one.warnings.len(), 1, "{:?}", one.warnings);
            assert_eq!(one, four);
        }

        #[test]
        fn what_one_reader_would_report_it_reports_however_the_file_is_read() {
            let text = big_obj();
            let late = text.len() * 9 / 10;
            let line_start = text[..late].rfind('\n').unwrap() + 1;
            let cases = [
                // An error late in the file: at its line and column.
                format!("{}v 1 2 x\n{}", &text[..line_start], &text[line_start..]),
                // A warning late in the file, and a negative index.
                format!(
                    "{}bevel on\nf -1 -2 -3\n{}",
                    &text[..line_start],
                    &text[line_start..]
                ),
                // An index past what is defined, late in the file.
                format!("{}f 1 2 999999\n", text),
                // A normal index past what is defined: a warning, the face without normals.
                format!("{}f 1//99999 2//1 3//1\n", text),
                // A library that is not a material library, in the middle.
                text.replace("mtllib b.mtl", "mtllib c.mtl"),
            ];
            let mut loader = |n: &str| match n {
                "c.mtl" => Some(("c.mtl".into(), "Kd 1 1 1\n".into())),
                _ => libraries(n),
            };
            for (i, case) in cases.iter().enumerate() {
                // The first four go back to one reader; the library fails at the join.
                let parts = in_pool(4, || {
                    parallel::parse("big.obj", case, &mut loader, &Limits::cli())
                });
                assert_eq!(parts.is_none(), i < 4, "case {i}");
                let [one, four] = [1, 4]
                    .map(|threads| in_pool(threads, || parse_obj("big.obj", case, &mut loader)));
                if i == 0 {
                    // At the bad number's line (counted here) and column.
                    let line = text[..line_start].matches('\n').count() + 1;
                    let e = one.as_ref().unwrap_err().to_string();
                    assert!(e.starts_with(&format!("big.obj:{line}:7: ")), "{e}");
                }
                match (one, four) {
                    (Ok(a), Ok(b)) => assert_eq!(a, b, "case {i}"),
                    (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "case {i}"),
                    (a, b) => panic!("case {i}: {:?} against {:?}", a.err(), b.err()),
                }
            }
            // The limit on triangles, crossed in the last part.
            let limits = Limits {
                max_triangles: 45_000,
                ..Limits::cli()
            };
            let [one, four] = [1, 4].map(|threads| {
                in_pool(threads, || {
                    parse_obj_with_limits("big.obj", &text, &mut libraries, &limits)
                })
            });
            let e = one.unwrap_err().to_string();
            assert!(e.contains("more than 45000 triangles"), "{e}");
            assert_eq!(e, four.unwrap_err().to_string());
        }
    }
}
