//! Texture maps: the lecture's O_d (and O_s, k_a, n, E, the transparency and the normal)
//! varying over a surface. The equation does not change: a texel replaces or scales one
//! coefficient of the material at the point being shaded.
//!
//! * [`Texture`]: a decoded image in linear values (colour maps decoded from sRGB, data maps
//!   read as they are) with its mip levels, built once, in parallel, and shared by every
//!   material that names the same file ([`TextureCache`]).
//! * [`TextureMap`]: a texture as one material uses it, with the MTL options (`-o`, `-s`,
//!   `-clamp`, `-bm`, `-imfchan`) in [`MapOptions`].
//! * [`Maps`]: the maps of one material, by [`MapKind`], and how they change the material
//!   ([`Maps::apply`]) and the normal ([`perturb_normal`]).
//! * [`footprint::lod`]: the one level-of-detail function; both backends reach it through the
//!   integrator, which knows each sample's ray cone.
//!
//! Conventions (docs/scene-format.md, "Textures"): OBJ's v = 0 is the image's bottom row, so
//! texel row = (1 − v)·height; texel (i, j)'s centre is at u = (i + 0.5)/width; the default
//! wrap is repeat (`-clamp on` clamps); mip levels halve each side (rounding down, at least 1)
//! and average in linear light with exact box weights, so odd sizes filter correctly.

pub mod footprint;
mod load;
pub mod options;

pub use load::{decode_texture, TextureCache, TextureError};
pub use options::{parse_map_statement, MapOptions, MapStatement};

use glam::{Vec2, Vec3A, Vec4};
use illum_shading::Material;
use rayon::prelude::*;
use std::sync::Arc;

/// How a texture file's values become linear values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorSpace {
    /// Decoded with the sRGB curve ([`srgb_decode`](crate::srgb::srgb_decode)): colour maps.
    Srgb,
    /// Read as they are (byte/255, or /65535 for 16-bit files): data maps.
    Linear,
}

impl ColorSpace {
    /// Both, for names.
    const ALL: [ColorSpace; 2] = [ColorSpace::Srgb, ColorSpace::Linear];

    /// The scene format's and the MTL option's name: `"srgb"`, `"linear"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ColorSpace::Srgb => "srgb",
            ColorSpace::Linear => "linear",
        }
    }

    /// The colour space [`name`](Self::name) names.
    #[must_use]
    pub fn from_name(name: &str) -> Option<ColorSpace> {
        ColorSpace::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// How texels are filtered (`shading.texture_filter`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    /// The texel the point falls in, at the full-size level (aliases: for teaching).
    Nearest,
    /// The four nearest texels of the full-size level, weighted by distance (aliases when
    /// minified).
    Bilinear,
    /// Bilinear within the two mip levels around the level of detail, blended: what
    /// `GL_LINEAR_MIPMAP_LINEAR` does. The default.
    #[default]
    Trilinear,
}

impl Filter {
    /// The scene format's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
        }
    }
}

/// The maps a material may have, in the MTL's terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapKind {
    /// `map_Ka`: scales `k_a` (colour).
    Ka,
    /// `map_Kd`: scales O_d, the diffuse colour (colour).
    Kd,
    /// `map_Ks`: scales O_s, the specular colour (colour).
    Ks,
    /// `map_Ns`: scales the exponent n (scalar).
    Ns,
    /// `map_d`: scales the opacity d, so `k_t = 1 − d·texel` (scalar).
    D,
    /// `map_Ke`: scales the emission E (colour).
    Ke,
    /// `bump` / `map_Bump`: a height field, its slope tilts the normal (scalar).
    Bump,
    /// `norm`: a tangent-space normal map (MikkTSpace frame, +Y towards v).
    Norm,
}

impl MapKind {
    /// Every kind, in the order [`Maps`] stores them.
    pub const ALL: [MapKind; 8] = [
        MapKind::Ka,
        MapKind::Kd,
        MapKind::Ks,
        MapKind::Ns,
        MapKind::D,
        MapKind::Ke,
        MapKind::Bump,
        MapKind::Norm,
    ];

    /// The scene format's key: `map_kd`, `bump`, `norm`, ...
    #[must_use]
    pub fn key(self) -> &'static str {
        match self {
            MapKind::Ka => "map_ka",
            MapKind::Kd => "map_kd",
            MapKind::Ks => "map_ks",
            MapKind::Ns => "map_ns",
            MapKind::D => "map_d",
            MapKind::Ke => "map_ke",
            MapKind::Bump => "bump",
            MapKind::Norm => "norm",
        }
    }

    /// The kind a scene key or an MTL statement names (case-insensitive; `map_bump` is
    /// `bump`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<MapKind> {
        let lower = name.to_ascii_lowercase();
        match lower.as_str() {
            "map_bump" | "bump" => Some(MapKind::Bump),
            "norm" | "map_norm" => Some(MapKind::Norm),
            _ => MapKind::ALL.into_iter().find(|k| k.key() == lower),
        }
    }

    /// What the map feeds, in the lecture's names, for `explain`.
    #[must_use]
    pub fn feeds(self) -> &'static str {
        match self {
            MapKind::Ka => "k_a",
            MapKind::Kd => "O_d",
            MapKind::Ks => "O_s",
            MapKind::Ns => "n",
            MapKind::D => "d (k_t = 1 − d)",
            MapKind::Ke => "E",
            MapKind::Bump => "N (bump)",
            MapKind::Norm => "N (normal map)",
        }
    }

    /// Whether the map holds colours (decoded from sRGB unless told otherwise) rather than
    /// data (read linear).
    #[must_use]
    pub fn is_color(self) -> bool {
        matches!(self, MapKind::Ka | MapKind::Kd | MapKind::Ks | MapKind::Ke)
    }

    /// The colour space a file of this kind is read in by default.
    #[must_use]
    pub fn default_color_space(self) -> ColorSpace {
        if self.is_color() {
            ColorSpace::Srgb
        } else {
            ColorSpace::Linear
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// Which channel a scalar map reads (`-imfchan`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Channel {
    /// Red.
    R,
    /// Green.
    G,
    /// Blue.
    B,
    /// The matte (alpha) channel; an image without one reads its luminance.
    M,
    /// Luminance: 0.2126 R + 0.7152 G + 0.0722 B of the linear values (Rec. 709).
    #[default]
    L,
}

impl Channel {
    /// Every channel, for names.
    const ALL: [Channel; 5] = [Channel::R, Channel::G, Channel::B, Channel::M, Channel::L];

    /// The channel [`name`](Self::name) names (the scene's `channel`, MTL's `-imfchan`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Channel> {
        Channel::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The scene format's name: `"r"`, `"g"`, `"b"`, `"m"`, `"l"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Channel::R => "r",
            Channel::G => "g",
            Channel::B => "b",
            Channel::M => "m",
            Channel::L => "l",
        }
    }

    /// The channel's value of a texel.
    ///
    /// ```
    /// use illum::texture::Channel;
    /// use glam::Vec4;
    /// let t = Vec4::new(1.0, 0.0, 0.0, 0.5);
    /// assert_eq!(Channel::R.of(t, true), 1.0);
    /// assert_eq!(Channel::M.of(t, true), 0.5);
    /// assert!((Channel::L.of(t, true) - 0.2126).abs() < 1e-7);
    /// assert!((Channel::M.of(t, false) - 0.2126).abs() < 1e-7); // no alpha: luminance
    /// ```
    #[must_use]
    pub fn of(self, t: Vec4, has_alpha: bool) -> f32 {
        match self {
            Channel::R => t.x,
            Channel::G => t.y,
            Channel::B => t.z,
            Channel::M if has_alpha => t.w,
            Channel::M | Channel::L => 0.2126 * t.x + 0.7152 * t.y + 0.0722 * t.z,
        }
    }
}

/// One level of a texture's mip chain: linear RGBA texels, row 0 the image's top row.
#[derive(Clone, Debug, PartialEq)]
pub struct MipLevel {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    texels: Vec<Vec4>,
}

impl MipLevel {
    /// Texel (`x`, `y`), column `x` from the left, row `y` from the top.
    #[must_use]
    #[inline]
    pub fn texel(&self, x: u32, y: u32) -> Vec4 {
        self.texels[(y * self.width + x) as usize]
    }
}

/// A decoded texture and its mip levels (level 0 the full size).
#[derive(Debug, PartialEq)]
pub struct Texture {
    levels: Vec<MipLevel>,
    /// Whether the file had an alpha channel (else alpha is 1).
    pub has_alpha: bool,
    /// The file it was read from, for messages and `explain`.
    pub source: String,
}

impl Texture {
    /// A texture from linear RGBA texels, row 0 at the top, with its mip levels built. The
    /// generated test textures and the decoders both come through here.
    ///
    /// # Panics
    /// If `texels.len() != width × height` or a side is 0.
    #[must_use]
    pub fn from_linear(
        width: u32,
        height: u32,
        texels: Vec<Vec4>,
        has_alpha: bool,
        source: impl Into<String>,
    ) -> Texture {
        assert!(width > 0 && height > 0 && texels.len() == (width * height) as usize);
        let mut levels = vec![MipLevel {
            width,
            height,
            texels,
        }];
        while let Some(next) = levels.last().and_then(downsample) {
            levels.push(next);
        }
        Texture {
            levels,
            has_alpha,
            source: source.into(),
        }
    }

    /// The mip levels, full size first, down to 1 × 1.
    #[must_use]
    pub fn levels(&self) -> &[MipLevel] {
        &self.levels
    }

    /// The full-size level's width and height.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.levels[0].width, self.levels[0].height)
    }

    /// The bytes its texels take, all levels.
    #[must_use]
    pub fn memory(&self) -> usize {
        self.levels
            .iter()
            .map(|l| l.texels.len() * std::mem::size_of::<Vec4>())
            .sum()
    }
}

/// The box weights that shrink `src` texels to `dst`: destination texel i covers the source
/// interval [i·s, (i + 1)·s] with s = src/dst, and each source texel counts with the length of
/// its overlap, divided by s. For src = 2·dst that is the 2 × 2 average; for odd sizes (5 → 2)
/// the middle texel is shared, half to each side.
///
/// ```
/// # use illum::texture::box_weights;
/// assert_eq!(box_weights(4, 2)[1], vec![(2, 0.5), (3, 0.5)]);
/// assert_eq!(box_weights(5, 2)[0], vec![(0, 0.4), (1, 0.4), (2, 0.2)]);
/// assert_eq!(box_weights(1, 1)[0], vec![(0, 1.0)]);
/// ```
#[must_use]
pub fn box_weights(src: u32, dst: u32) -> Vec<Vec<(u32, f32)>> {
    let s = f64::from(src) / f64::from(dst);
    (0..dst)
        .map(|i| {
            let (a, b) = (f64::from(i) * s, f64::from(i + 1) * s);
            (a.floor() as u32..(b.ceil() as u32).min(src))
                .filter_map(|k| {
                    let overlap = b.min(f64::from(k + 1)) - a.max(f64::from(k));
                    (overlap > 1e-9).then(|| (k, (overlap / s) as f32))
                })
                .collect()
        })
        .collect()
}

/// The next mip level: each side halved, rounding down, at least 1; `None` at 1 × 1.
fn downsample(l: &MipLevel) -> Option<MipLevel> {
    if l.width == 1 && l.height == 1 {
        return None;
    }
    let (w, h) = ((l.width / 2).max(1), (l.height / 2).max(1));
    let (wx, wy) = (box_weights(l.width, w), box_weights(l.height, h));
    let mut texels = vec![Vec4::ZERO; (w * h) as usize];
    texels
        .par_chunks_mut(w as usize)
        .enumerate()
        .for_each(|(y, row)| {
            for (x, out) in row.iter_mut().enumerate() {
                let mut sum = Vec4::ZERO;
                for &(sy, fy) in &wy[y] {
                    for &(sx, fx) in &wx[x] {
                        sum += (fx * fy) * l.texel(sx, sy);
                    }
                }
                *out = sum;
            }
        });
    Some(MipLevel {
        width: w,
        height: h,
        texels,
    })
}

/// One texel a look-up read, for `explain`: its level, column and row, its weight in the
/// result, and its decoded value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fetch {
    /// Mip level (0: full size).
    pub level: u32,
    /// Column.
    pub x: u32,
    /// Row from the top.
    pub y: u32,
    /// Its weight in the filtered value.
    pub weight: f32,
    /// Its linear value.
    pub value: Vec4,
}

/// A texture as one material uses it: the shared texture and this use's options.
#[derive(Clone, Debug)]
pub struct TextureMap {
    /// The decoded texture, shared.
    pub texture: Arc<Texture>,
    /// `-o`, `-s`, `-clamp`, `-bm`, `-imfchan`, the colour space.
    pub options: MapOptions,
}

impl PartialEq for TextureMap {
    /// The same texture (one shared, or two equal: read twice from the same file) with the
    /// same options.
    fn eq(&self, other: &TextureMap) -> bool {
        self.options == other.options
            && (Arc::ptr_eq(&self.texture, &other.texture) || self.texture == other.texture)
    }
}

impl TextureMap {
    /// The map's texture coordinates for a surface's (u, v): `u·s + o` per axis (MTL `-s`,
    /// `-o`).
    #[must_use]
    #[inline]
    pub fn coords(&self, uv: Vec2) -> Vec2 {
        uv * self.options.scale + self.options.offset
    }

    /// The filtered value at the surface's (u, v) with level of detail `lod` (from
    /// [`footprint::lod`]), handing each texel read to `fetch`.
    pub fn sample(
        &self,
        uv: Vec2,
        lod: f32,
        filter: Filter,
        fetch: &mut impl FnMut(Fetch),
    ) -> Vec4 {
        let st = self.coords(uv);
        let levels = &self.texture.levels;
        match filter {
            Filter::Nearest => self.nearest(0, st, fetch),
            Filter::Bilinear => self.bilinear(0, st, 1.0, fetch),
            Filter::Trilinear => {
                let last = (levels.len() - 1) as f32;
                let l = if lod.is_nan() {
                    0.0
                } else {
                    lod.clamp(0.0, last)
                };
                let l0 = l.floor();
                let f = l - l0;
                if f == 0.0 {
                    self.bilinear(l0 as usize, st, 1.0, fetch)
                } else {
                    (1.0 - f) * self.bilinear(l0 as usize, st, 1.0 - f, fetch)
                        + f * self.bilinear(l0 as usize + 1, st, f, fetch)
                }
            }
        }
    }

    /// Wraps a texel index into [0, n): repeat, or clamp to the edge.
    #[inline]
    fn wrap(&self, i: i64, n: u32) -> u32 {
        if self.options.clamp {
            i.clamp(0, i64::from(n) - 1) as u32
        } else {
            i.rem_euclid(i64::from(n)) as u32
        }
    }

    /// The position in texels of level `l`: x = s·width − ½, y = (1 − t)·height − ½, so that
    /// texel centres are at integers.
    #[inline]
    fn texel_position(&self, level: &MipLevel, st: Vec2) -> (f64, f64) {
        let st = if self.options.clamp {
            st.clamp(Vec2::ZERO, Vec2::ONE)
        } else {
            st
        };
        (
            f64::from(st.x) * f64::from(level.width) - 0.5,
            (1.0 - f64::from(st.y)) * f64::from(level.height) - 0.5,
        )
    }

    fn nearest(&self, l: usize, st: Vec2, fetch: &mut impl FnMut(Fetch)) -> Vec4 {
        let level = &self.texture.levels[l];
        let (x, y) = self.texel_position(level, st);
        let (x, y) = (
            self.wrap((x + 0.5).floor() as i64, level.width),
            self.wrap((y + 0.5).floor() as i64, level.height),
        );
        let value = level.texel(x, y);
        fetch(Fetch {
            level: l as u32,
            x,
            y,
            weight: 1.0,
            value,
        });
        value
    }

    /// Bilinear within level `l`; `share` is this level's weight in the result (for the
    /// fetches' weights).
    fn bilinear(&self, l: usize, st: Vec2, share: f32, fetch: &mut impl FnMut(Fetch)) -> Vec4 {
        let level = &self.texture.levels[l];
        let (x, y) = self.texel_position(level, st);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let mut sum = Vec4::ZERO;
        for (dy, wy) in [(0, 1.0 - fy), (1, fy)] {
            for (dx, wx) in [(0, 1.0 - fx), (1, fx)] {
                let w = wx * wy;
                if w == 0.0 {
                    continue;
                }
                let (tx, ty) = (
                    self.wrap(x0 + dx, level.width),
                    self.wrap(y0 + dy, level.height),
                );
                let value = level.texel(tx, ty);
                fetch(Fetch {
                    level: l as u32,
                    x: tx,
                    y: ty,
                    weight: w * share,
                    value,
                });
                sum += w * value;
            }
        }
        sum
    }

    /// The map's scalar: its `-imfchan` channel (default: alpha for `map_d`, luminance for
    /// the others).
    #[must_use]
    pub fn scalar(&self, kind: MapKind, t: Vec4) -> f32 {
        let channel = self.options.channel.unwrap_or(if kind == MapKind::D {
            Channel::M
        } else {
            Channel::L
        });
        channel.of(t, self.texture.has_alpha)
    }
}

/// Which maps a render applies (`shading.textures`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Selection {
    /// Every map.
    #[default]
    All,
    /// None: materials render untextured.
    None,
    /// This one alone.
    Only(MapKind),
}

impl Selection {
    /// Whether maps of `kind` are applied.
    #[must_use]
    #[inline]
    pub fn applies(self, kind: MapKind) -> bool {
        match self {
            Selection::All => true,
            Selection::None => false,
            Selection::Only(k) => k == kind,
        }
    }

    /// The scene format's value: `"on"`, `"off"`, or a map's key.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Selection::All => "on",
            Selection::None => "off",
            Selection::Only(k) => k.key(),
        }
    }
}

/// The maps of one material.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Maps {
    maps: [Option<TextureMap>; 8],
    /// Whether `map_d` applies: the material's transparency comes from `d` (MTL `illum` 4, 6
    /// and 7 without `Tf`, 9; and every scene-file material), so the map scales the same
    /// transparency a scalar `d` sets and has no second meaning.
    pub alpha: bool,
}

/// What a material's look-ups at one point gave, for `explain` and the passes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lookups {
    /// The surface's (u, v).
    pub uv: Vec2,
    /// The ray cone's width at the hit over |cos θ|: the footprint, in world units.
    pub footprint: f32,
    /// Each map read: its kind, level of detail, filtered value and texels.
    pub maps: Vec<Lookup>,
}

/// One map's look-up.
#[derive(Clone, Debug, PartialEq)]
pub struct Lookup {
    /// Which map.
    pub kind: MapKind,
    /// The file.
    pub source: String,
    /// The level of detail λ (≤ 0: magnified, the full-size level).
    pub lod: f32,
    /// The filtered value (linear).
    pub value: Vec4,
    /// The texels read.
    pub fetches: Vec<Fetch>,
}

/// Where a point lies on its surface, for texturing: (u, v), the texture-space area per unit
/// of surface area (for the level of detail), and the tangent frame (for normal and bump
/// maps): `tangent` along +u and `bitangent` along +v, in world space, not normalised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceUv {
    /// The texture coordinates.
    pub uv: Vec2,
    /// |du dv| per unit area of the surface: (uv area)/(world area) of a triangle.
    pub density: f32,
    /// ∂P/∂u direction (a mesh's MikkTSpace tangent).
    pub tangent: Vec3A,
    /// ∂P/∂v direction (a mesh's MikkTSpace bitangent, sign · N × T).
    pub bitangent: Vec3A,
}

impl Maps {
    /// No maps.
    #[must_use]
    pub fn new(alpha: bool) -> Maps {
        Maps {
            maps: Default::default(),
            alpha,
        }
    }

    /// The map of `kind`, if there is one.
    #[must_use]
    pub fn get(&self, kind: MapKind) -> Option<&TextureMap> {
        self.maps[kind.index()].as_ref()
    }

    /// Sets the map of `kind`.
    pub fn set(&mut self, kind: MapKind, map: TextureMap) {
        self.maps[kind.index()] = Some(map);
    }

    /// Whether there are no maps.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.maps.iter().all(Option::is_none)
    }

    /// The maps, with their kinds.
    pub fn iter(&self) -> impl Iterator<Item = (MapKind, &TextureMap)> {
        MapKind::ALL
            .into_iter()
            .filter_map(|k| self.get(k).map(|m| (k, m)))
    }

    /// Whether a normal or bump map perturbs the normal (under `selection`).
    #[must_use]
    pub fn perturbs_normal(&self, selection: Selection) -> bool {
        [MapKind::Bump, MapKind::Norm]
            .into_iter()
            .any(|k| selection.applies(k) && self.get(k).is_some())
    }

    /// `base` with this material's maps applied at `at`, the footprint `footprint` (the cone
    /// width at the hit over |cos θ|, world units): each map read by [`TextureMap::sample`] at
    /// the level of detail [`footprint::lod`] gives, then
    ///
    /// * `map_Ka`: k_a ← k_a ⊙ T; `map_Kd`: O_d ← O_d ⊙ T; `map_Ks`: O_s ← O_s ⊙ T;
    ///   `map_Ke`: E ← E ⊙ T (the texel's RGB);
    /// * `map_Ns`: n ← n · t; `map_d` (where [`Maps::alpha`]): k_t ← 1 − (1 − k_t)·t, which is
    ///   1 − d·t when k_t = 1 − d (t: the map's channel).
    ///
    /// Bump and normal maps change the normal, not the material ([`perturb_normal`]); their
    /// look-ups are made there. `record` gets each look-up when it is `Some`.
    ///
    /// ```
    /// use illum::texture::{Filter, MapKind, MapOptions, Maps, Selection, SurfaceUv, Texture, TextureMap};
    /// use illum_shading::Material;
    /// use glam::{Vec2, Vec3A, Vec4};
    /// use std::sync::Arc;
    /// // A 2 × 1 texture: red on the left, blue on the right.
    /// let t = Texture::from_linear(2, 1, vec![Vec4::new(1.0, 0.0, 0.0, 1.0), Vec4::new(0.0, 0.0, 1.0, 1.0)], false, "t");
    /// let mut maps = Maps::new(true);
    /// maps.set(MapKind::Kd, TextureMap { texture: Arc::new(t), options: MapOptions::default() });
    /// let base = Material::lecture(0.1, 0.8, 0.0, 1.0, Vec3A::splat(0.5));
    /// // u = 0.25 is the left texel's centre: O_d = 0.5 · red.
    /// let at = SurfaceUv { uv: Vec2::new(0.25, 0.5), density: 1.0, tangent: Vec3A::X, bitangent: Vec3A::Y };
    /// let m = maps.apply(&base, &at, 0.0, Filter::Trilinear, Selection::All, None);
    /// assert_eq!(m.o_d, Vec3A::new(0.5, 0.0, 0.0));
    /// ```
    #[must_use]
    pub fn apply(
        &self,
        base: &Material,
        at: &SurfaceUv,
        footprint: f32,
        filter: Filter,
        selection: Selection,
        mut record: Option<&mut Lookups>,
    ) -> Material {
        let mut m = *base;
        for (kind, map) in self.iter() {
            if !selection.applies(kind)
                || matches!(kind, MapKind::Bump | MapKind::Norm)
                || (kind == MapKind::D && !self.alpha)
            {
                continue;
            }
            let t = look_up(kind, map, at, footprint, filter, record.as_deref_mut());
            let rgb = Vec3A::new(t.x, t.y, t.z);
            match kind {
                MapKind::Ka => m.k_a *= rgb,
                MapKind::Kd => m.o_d *= rgb,
                MapKind::Ks => m.o_s *= rgb,
                MapKind::Ke => m.emission *= rgb,
                MapKind::Ns => m.n *= map.scalar(kind, t),
                MapKind::D => {
                    m.k_t = Vec3A::ONE - (Vec3A::ONE - m.k_t) * map.scalar(kind, t);
                }
                MapKind::Bump | MapKind::Norm => {}
            }
        }
        m
    }
}

/// One map's filtered value at `at`, recorded when asked.
fn look_up(
    kind: MapKind,
    map: &TextureMap,
    at: &SurfaceUv,
    footprint: f32,
    filter: Filter,
    record: Option<&mut Lookups>,
) -> Vec4 {
    let lod = footprint::lod(footprint, at.density, map);
    match record {
        None => map.sample(at.uv, lod, filter, &mut |_| {}),
        Some(r) => {
            let mut fetches = Vec::new();
            let value = map.sample(at.uv, lod, filter, &mut |f| fetches.push(f));
            r.maps.push(Lookup {
                kind,
                source: map.texture.source.clone(),
                lod,
                value,
                fetches,
            });
            value
        }
    }
}

/// The shading normal `n` (unit, on the side being shaded) tilted by the material's normal
/// map or, failing one, its bump map, at `at`:
///
/// * **normal map** (`norm`): the texel t decodes to n_t = 2t − 1 in the tangent frame, and
///   N' = normalize(n_t.x T + n_t.y B + n_t.z N) with T, B the MikkTSpace tangent and
///   bitangent, as the bakers write them (OpenGL's +Y: green points towards +v). A texel
///   (0.5, 0.5, 1) leaves N as it is.
/// * **bump map** (`bump`, `-bm` scale b): the height h, filtered as every map is, is read at
///   the point and one full-size texel further along u and along v; with those differences
///   Δu, Δv, N' = normalize(N − b (Δu T̂ + Δv B̂)), T̂, B̂ the unit tangent and bitangent
///   (the height rises by Δu per texel, so the surface tilts against it). The step is the
///   full-size level's texel whatever level the footprint reads, so the strength does not
///   change with distance; a normal map made with n = normalize(−s ∂h/∂u, −s ∂h/∂v, 1), the
///   derivatives per unit of u and v, is the bump map with b = s·W (W the texture's width).
///
/// `sign` is +1 on the outside, −1 inside (the tangent frame flips with the normal).
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn perturb_normal(
    maps: &Maps,
    n: Vec3A,
    sign: f32,
    at: &SurfaceUv,
    footprint: f32,
    filter: Filter,
    selection: Selection,
    mut record: Option<&mut Lookups>,
) -> Vec3A {
    let (t, b) = (sign * at.tangent, sign * at.bitangent);
    if let Some(map) = maps
        .get(MapKind::Norm)
        .filter(|_| selection.applies(MapKind::Norm))
    {
        let texel = look_up(
            MapKind::Norm,
            map,
            at,
            footprint,
            filter,
            record.as_deref_mut(),
        );
        let nt = 2.0 * Vec3A::new(texel.x, texel.y, texel.z) - Vec3A::ONE;
        return (nt.x * t + nt.y * b + nt.z * n)
            .try_normalize()
            .unwrap_or(n);
    }
    if let Some(map) = maps
        .get(MapKind::Bump)
        .filter(|_| selection.applies(MapKind::Bump))
    {
        let (w, h) = map.texture.size();
        let du = Vec2::new(1.0 / (w as f32 * map.options.scale.x), 0.0);
        let dv = Vec2::new(0.0, 1.0 / (h as f32 * map.options.scale.y));
        let height = |uv: Vec2, rec: Option<&mut Lookups>| {
            map.scalar(
                MapKind::Bump,
                look_up(
                    MapKind::Bump,
                    map,
                    &SurfaceUv { uv, ..*at },
                    footprint,
                    filter,
                    rec,
                ),
            )
        };
        let h0 = height(at.uv, record.as_deref_mut());
        let hu = height(at.uv + du, record.as_deref_mut());
        let hv = height(at.uv + dv, record);
        let bm = map.options.bump_multiplier;
        let tilted =
            n - bm * ((hu - h0) * t.normalize_or_zero() + (hv - h0) * b.normalize_or_zero());
        return tilted.try_normalize().unwrap_or(n);
    }
    n
}
