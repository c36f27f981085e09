//! The JSON vocabulary of GL state: reading, GL's defaults, and validation.
//!
//! The rules are those of `tools/gl-reference/caseio.py`, which the Mesa reference tool reads
//! its cases with, so both sides see the same inputs: every key but `vertices` (and a vertex's
//! `position`) is optional and takes the value `glGet` reports in a fresh context; unknown keys,
//! wrong types and `null` where a value is expected are errors; out-of-range values are the
//! errors GL raises as `GL_INVALID_VALUE`.

use illum_shading::GL_MAX_EXPONENT;
use serde::de::{Deserialize, Deserializer};
use serde_json::Value;

/// `GL_MAX_LIGHTS` of the reference (and the minimum GL guarantees).
pub const MAX_LIGHTS: usize = 8;

/// The largest `GL_SHININESS` and `GL_SPOT_EXPONENT` GL accepts: the shading crate's
/// [`GL_MAX_EXPONENT`], the one place the number is written.
pub use illum_shading::GL_MAX_EXPONENT as MAX_EXPONENT;

/// An RGBA colour as GL takes it: any finite values, clamped only after lighting.
pub type Rgba = [f32; 4];

/// `glLightModel`: the global ambient and the three switches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightModel {
    /// `GL_LIGHT_MODEL_AMBIENT` (`a_cs`), default (0.2, 0.2, 0.2, 1).
    pub ambient: Rgba,
    /// `GL_LIGHT_MODEL_LOCAL_VIEWER`: `V = normalize(−P)` when true, `(0, 0, 1)` when false
    /// (the default).
    pub local_viewer: bool,
    /// `GL_LIGHT_MODEL_TWO_SIDE`, default false.
    pub two_side: bool,
    /// `GL_LIGHT_MODEL_COLOR_CONTROL = GL_SEPARATE_SPECULAR_COLOR` (default
    /// `GL_SINGLE_COLOR`, false).
    pub separate_specular: bool,
}

impl Default for LightModel {
    fn default() -> LightModel {
        LightModel {
            ambient: [0.2, 0.2, 0.2, 1.0],
            local_viewer: false,
            two_side: false,
            separate_specular: false,
        }
    }
}

/// `glMaterial` for one face.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlMaterial {
    /// `GL_AMBIENT` (`a_cm`), default (0.2, 0.2, 0.2, 1).
    pub ambient: Rgba,
    /// `GL_DIFFUSE` (`d_cm`), default (0.8, 0.8, 0.8, 1); its alpha is the lit alpha.
    pub diffuse: Rgba,
    /// `GL_SPECULAR` (`s_cm`), default (0, 0, 0, 1).
    pub specular: Rgba,
    /// `GL_EMISSION` (`e_cm`), default (0, 0, 0, 1).
    pub emission: Rgba,
    /// `GL_SHININESS` (`s_rm`), in [0, 128], default 0.
    pub shininess: f32,
}

impl Default for GlMaterial {
    fn default() -> GlMaterial {
        GlMaterial {
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.8, 0.8, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            emission: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }
}

/// `glLight` for one light, in eye space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlLight {
    /// `GL_POSITION` (`P_pli`): `w = 0` is a light at infinity in direction (x, y, z), otherwise
    /// a light at (x, y, z)/w. Default (0, 0, 1, 0).
    pub position: [f32; 4],
    /// `GL_AMBIENT` (`a_cli`), default (0, 0, 0, 1).
    pub ambient: Rgba,
    /// `GL_DIFFUSE` (`d_cli`): white for light 0, black for the others.
    pub diffuse: Rgba,
    /// `GL_SPECULAR` (`s_cli`): white for light 0, black for the others.
    pub specular: Rgba,
    /// `GL_SPOT_DIRECTION` (`s_dli`), default (0, 0, −1); need not be unit.
    pub spot_direction: [f32; 3],
    /// `GL_SPOT_EXPONENT` (`s_rli`), in [0, 128], default 0.
    pub spot_exponent: f32,
    /// `GL_SPOT_CUTOFF` (`c_rli`) in degrees: [0, 90], or 180 (the default) for no cone.
    pub spot_cutoff: f32,
    /// `GL_CONSTANT_ATTENUATION` (`k_0i`), ≥ 0, default 1.
    pub constant_attenuation: f32,
    /// `GL_LINEAR_ATTENUATION` (`k_1i`), ≥ 0, default 0.
    pub linear_attenuation: f32,
    /// `GL_QUADRATIC_ATTENUATION` (`k_2i`), ≥ 0, default 0.
    pub quadratic_attenuation: f32,
}

impl GlLight {
    /// GL's defaults for light `index` (OpenGL 1.5 table 6.10): `GL_LIGHT0` has a white diffuse
    /// and specular colour, every other light black.
    #[must_use]
    pub fn default_for(index: usize) -> GlLight {
        let colour = if index == 0 {
            [1.0, 1.0, 1.0, 1.0]
        } else {
            [0.0, 0.0, 0.0, 1.0]
        };
        GlLight {
            position: [0.0, 0.0, 1.0, 0.0],
            ambient: [0.0, 0.0, 0.0, 1.0],
            diffuse: colour,
            specular: colour,
            spot_direction: [0.0, 0.0, -1.0],
            spot_exponent: 0.0,
            spot_cutoff: 180.0,
            constant_attenuation: 1.0,
            linear_attenuation: 0.0,
            quadratic_attenuation: 0.0,
        }
    }
}

/// `GL_FOG_MODE`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GlFogMode {
    /// `f = (end − c)/(end − start)`.
    Linear,
    /// `f = exp(−density·c)`, GL's default mode.
    #[default]
    Exp,
    /// `f = exp(−(density·c)²)`.
    Exp2,
}

/// `glFog`, enabled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GlFog {
    /// `GL_FOG_MODE`, default `exp`.
    pub mode: GlFogMode,
    /// `GL_FOG_START`, default 0.
    pub start: f32,
    /// `GL_FOG_END`, default 1.
    pub end: f32,
    /// `GL_FOG_DENSITY`, ≥ 0, default 1.
    pub density: f32,
    /// `GL_FOG_COLOR`, default (0, 0, 0, 0); clamped to [0, 1] when used (§3.10).
    pub color: Rgba,
}

impl Default for GlFog {
    fn default() -> GlFog {
        GlFog {
            mode: GlFogMode::Exp,
            start: 0.0,
            end: 1.0,
            density: 1.0,
            color: [0.0; 4],
        }
    }
}

/// Which face of its primitive a vertex is lit for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// A front-facing primitive (the default).
    #[default]
    Front,
    /// A back-facing primitive: under two-sided lighting it takes the back material and −n.
    Back,
}

/// One vertex: in eye space, or in object space when the case has a [`Case::modelview`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertex {
    /// The position (eye space: the eye at the origin, looking down −z).
    pub position: [f32; 3],
    /// The normal, not necessarily unit; never zero while [`Case::normalize`] is on.
    /// Default (0, 0, 1).
    pub normal: [f32; 3],
    /// The face of its primitive.
    pub side: Side,
    /// The current colour (`glColor`), default (1, 1, 1, 1) as in a fresh context. Lighting
    /// reads it only through [`Case::color_material`].
    pub color: Rgba,
}

/// `glColorMaterial`'s face: which materials follow the current colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorMaterialFace {
    /// `GL_FRONT`.
    Front,
    /// `GL_BACK`.
    Back,
    /// `GL_FRONT_AND_BACK`, GL's default.
    #[default]
    FrontAndBack,
}

/// `glColorMaterial`'s mode: which material colour the current colour replaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorMaterialMode {
    /// `GL_EMISSION` (`e_cm`).
    Emission,
    /// `GL_AMBIENT` (`a_cm`).
    Ambient,
    /// `GL_DIFFUSE` (`d_cm`), whose alpha is the lit alpha.
    Diffuse,
    /// `GL_SPECULAR` (`s_cm`).
    Specular,
    /// `GL_AMBIENT_AND_DIFFUSE`, GL's default: both `a_cm` and `d_cm`.
    #[default]
    AmbientAndDiffuse,
}

/// `glColorMaterial(face, mode)` with `GL_COLOR_MATERIAL` enabled (OpenGL 1.5 §2.14.3): each
/// vertex's current colour stands for the material colour `mode` of the face(s) `face`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ColorMaterial {
    /// Which faces' materials follow the colour.
    pub face: ColorMaterialFace,
    /// Which of their colours.
    pub mode: ColorMaterialMode,
}

impl ColorMaterial {
    /// Whether the material of `side` follows the current colour.
    #[must_use]
    pub fn applies_to(&self, side: Side) -> bool {
        matches!(
            (self.face, side),
            (ColorMaterialFace::FrontAndBack, _)
                | (ColorMaterialFace::Front, Side::Front)
                | (ColorMaterialFace::Back, Side::Back)
        )
    }

    /// `material` with the colour `mode` replaced by `color`.
    ///
    /// ```
    /// use illum::gl::{ColorMaterial, ColorMaterialMode, GlMaterial};
    /// let cm = ColorMaterial { mode: ColorMaterialMode::Diffuse, ..ColorMaterial::default() };
    /// let m = cm.apply(GlMaterial::default(), [1.0, 0.0, 0.0, 0.5]);
    /// assert_eq!(m.diffuse, [1.0, 0.0, 0.0, 0.5]);
    /// assert_eq!(m.ambient, [0.2, 0.2, 0.2, 1.0]); // untouched
    /// ```
    #[must_use]
    pub fn apply(&self, mut material: GlMaterial, color: Rgba) -> GlMaterial {
        match self.mode {
            ColorMaterialMode::Emission => material.emission = color,
            ColorMaterialMode::Ambient => material.ambient = color,
            ColorMaterialMode::Diffuse => material.diffuse = color,
            ColorMaterialMode::Specular => material.specular = color,
            ColorMaterialMode::AmbientAndDiffuse => {
                material.ambient = color;
                material.diffuse = color;
            }
        }
        material
    }
}

/// A column-major 4 × 4 matrix, as `glLoadMatrixf` takes it and `glGetFloatv` returns it.
pub type Matrix = [f32; 16];

/// One case: a complete lighting state and the vertices to light with it.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// The case's name (`"case i"` when it has none).
    pub name: String,
    /// `glLightModel`.
    pub light_model: LightModel,
    /// The front material (`GL_FRONT`).
    pub material: GlMaterial,
    /// The back material (`GL_BACK`); the front one when the input gives `null` or nothing.
    pub back_material: GlMaterial,
    /// The enabled lights, `GL_LIGHT0` first; at most [`MAX_LIGHTS`].
    pub lights: Vec<GlLight>,
    /// Fog, if enabled.
    pub fog: Option<GlFog>,
    /// `GL_MODELVIEW` while the lights were given and the vertices drawn, column-major; `None`
    /// is the identity (everything in eye space). With it, vertices, normals, light
    /// positions and spot directions are in object space and GL moves them to eye space
    /// (§2.11.3, §2.14.2): `P_e = M P`, `n_e = n M⁻¹`, spot direction `M₃ s`. It must be
    /// affine (last row 0, 0, 0, 1) with an invertible upper 3 × 3.
    pub modelview: Option<Matrix>,
    /// `GL_NORMALIZE`: normals are made unit length after the transform. On by default in
    /// this vocabulary (GL's own default is off), so cases without the key mean what they
    /// always did.
    pub normalize: bool,
    /// `GL_RESCALE_NORMAL` (default off): with `normalize` off, transformed normals are
    /// scaled by `f = 1/√(m₃₁² + m₃₂² + m₃₃²)` of `M⁻¹` (§2.11.3).
    pub rescale_normal: bool,
    /// `GL_COLOR_MATERIAL`, if enabled.
    pub color_material: Option<ColorMaterial>,
    /// The vertices: at least one for `illum shade` ([`parse_cases`]); none needed for a
    /// shader ([`parse_states`]).
    pub vertices: Vec<Vertex>,
}

/// Why cases could not be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum GlError {
    /// The text is not JSON.
    #[error("line {line} column {column}: {message}")]
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde_json said.
        message: String,
    },
    /// The JSON is neither `{"cases": [...]}` nor one case object.
    #[error("{0}")]
    Shape(String),
    /// One case is wrong: an unknown key, a wrong type, a missing key or an out-of-range value.
    #[error("{}: {}{message}", case_label(*.index, .name.as_deref()), at(*.line, *.column))]
    Case {
        /// The case's index in the input, from 0.
        index: usize,
        /// The case's name, if it has one.
        name: Option<String>,
        /// The key at fault (`"material.shininess"`, `"lights[2].spot_cutoff"`), when known.
        key: Option<String>,
        /// Where in the text, when serde_json knows (unknown keys and wrong types).
        line: Option<usize>,
        /// The column, with `line`.
        column: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

fn case_label(index: usize, name: Option<&str>) -> String {
    match name {
        Some(n) => format!(
            "case {index} ({})",
            serde_json::to_string(n).unwrap_or_default()
        ),
        None => format!("case {index}"),
    }
}

fn at(line: Option<usize>, column: Option<usize>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!("line {l} column {c}: "),
        _ => String::new(),
    }
}

// ---- the raw form: the JSON as it is, every optional key an Option ----

/// An optional key whose value, when present, must not be `null`.
fn present<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    T::deserialize(d).map(Some)
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[allow(dead_code)] // read only for the position of an error
    cases: Vec<RawCase>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCase {
    #[serde(default, deserialize_with = "present")]
    name: Option<String>,
    #[serde(default, deserialize_with = "present")]
    light_model: Option<RawLightModel>,
    #[serde(default, deserialize_with = "present")]
    material: Option<RawMaterial>,
    #[serde(default)]
    back_material: Option<RawMaterial>,
    #[serde(default, deserialize_with = "present")]
    lights: Option<Vec<RawLight>>,
    #[serde(default)]
    fog: Option<RawFog>,
    #[serde(default, deserialize_with = "present")]
    modelview: Option<[f64; 16]>,
    #[serde(default, deserialize_with = "present")]
    normalize: Option<bool>,
    #[serde(default, deserialize_with = "present")]
    rescale_normal: Option<bool>,
    #[serde(default)]
    color_material: Option<RawColorMaterial>,
    #[serde(default)]
    vertices: Option<Vec<RawVertex>>,
}

/// Only for the position of a missing `vertices` key.
#[derive(serde::Deserialize)]
struct NeedsVertices {
    #[allow(dead_code)]
    vertices: serde::de::IgnoredAny,
}

#[derive(serde::Deserialize)]
struct NeedsVerticesFile {
    #[allow(dead_code)]
    cases: Vec<NeedsVertices>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawColorMaterial {
    #[serde(default, deserialize_with = "present")]
    face: Option<ColorMaterialFace>,
    #[serde(default, deserialize_with = "present")]
    mode: Option<ColorMaterialMode>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLightModel {
    #[serde(default, deserialize_with = "present")]
    ambient: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    local_viewer: Option<bool>,
    #[serde(default, deserialize_with = "present")]
    two_side: Option<bool>,
    #[serde(default, deserialize_with = "present")]
    separate_specular: Option<bool>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    #[serde(default, deserialize_with = "present")]
    ambient: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    diffuse: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    specular: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    emission: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    shininess: Option<f64>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    #[serde(default, deserialize_with = "present")]
    position: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    ambient: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    diffuse: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    specular: Option<[f64; 4]>,
    #[serde(default, deserialize_with = "present")]
    spot_direction: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "present")]
    spot_exponent: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    spot_cutoff: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    constant_attenuation: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    linear_attenuation: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    quadratic_attenuation: Option<f64>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFog {
    #[serde(default, deserialize_with = "present")]
    mode: Option<GlFogMode>,
    #[serde(default, deserialize_with = "present")]
    start: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    end: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    density: Option<f64>,
    #[serde(default, deserialize_with = "present")]
    color: Option<[f64; 4]>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVertex {
    position: [f64; 3],
    #[serde(default, deserialize_with = "present")]
    normal: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "present")]
    side: Option<Side>,
    #[serde(default, deserialize_with = "present")]
    color: Option<[f64; 4]>,
}

// ---- reading ----

/// Read cases from JSON text: `{"cases": [...]}` or a single case object.
///
/// ```
/// use illum::gl::{parse_cases, GlError};
/// let cases = parse_cases(r#"{"vertices": [{"position": [0, 0, -5]}]}"#).unwrap();
/// assert_eq!(cases[0].name, "case 0");
/// assert_eq!(cases[0].material.diffuse, [0.8, 0.8, 0.8, 1.0]); // GL's default material
/// let bad = r#"{"cases": [{"material": {"shininess": 200}, "vertices": [{"position": [0, 0, -1]}]}]}"#;
/// let e = parse_cases(bad).unwrap_err();
/// assert_eq!(e.to_string(), "case 0: material.shininess = 200 is outside [0, 128] (GL_INVALID_VALUE)");
/// ```
///
/// # Errors
/// [`GlError::Syntax`] (with line and column) for text that is not JSON, [`GlError::Shape`] for
/// JSON of another shape, and [`GlError::Case`] naming the case and, where it can, the key or
/// the line and column.
pub fn parse_cases(text: &str) -> Result<Vec<Case>, GlError> {
    parse(text, true)
}

/// Read GL states for a shader: [`parse_cases`] with the same keys, defaults and errors, but
/// `vertices` may be left out (a shader lights whatever the engine draws).
///
/// ```
/// use illum::gl::parse_states;
/// let s = parse_states(r#"{"lights": [{}], "modelview": [2,0,0,0, 0,2,0,0, 0,0,2,0, 0,0,0,1]}"#).unwrap();
/// assert!(s[0].vertices.is_empty());
/// assert_eq!(s[0].modelview.unwrap()[0], 2.0);
/// let e = parse_states(r#"{"lights": [{"spot_cutoff": 91}]}"#).unwrap_err();
/// assert_eq!(e.to_string(), "case 0: lights[0].spot_cutoff = 91 is outside [0, 90] and not 180 (GL_INVALID_VALUE)");
/// ```
///
/// # Errors
/// As [`parse_cases`], less the empty vertex list.
pub fn parse_states(text: &str) -> Result<Vec<Case>, GlError> {
    parse(text, false)
}

fn parse(text: &str, need_vertices: bool) -> Result<Vec<Case>, GlError> {
    let value: Value = serde_json::from_str(text).map_err(|e| GlError::Syntax {
        line: e.line(),
        column: e.column(),
        message: bare_message(&e),
    })?;
    let Value::Object(top) = &value else {
        return Err(GlError::Shape(
            "the input must be an object: {\"cases\": [...]} or one case".to_owned(),
        ));
    };
    let (raw_cases, single): (Vec<&Value>, bool) = match top.get("cases") {
        Some(Value::Array(list)) => {
            if let Some(k) = top.keys().find(|k| *k != "cases") {
                return Err(GlError::Shape(format!(
                    "unknown top-level key {}: the input is {{\"cases\": [...]}} or one case",
                    serde_json::to_string(k).unwrap_or_default()
                )));
            }
            (list.iter().collect(), false)
        }
        Some(_) => {
            return Err(GlError::Shape(
                "`cases` must be a list of case objects".to_owned(),
            ))
        }
        None => (vec![&value], true),
    };
    raw_cases
        .into_iter()
        .enumerate()
        .map(|(index, v)| {
            let name = v.get("name").and_then(Value::as_str).map(str::to_owned);
            let raw = RawCase::deserialize(v).map_err(|e| {
                // The same error, with its position: the cases before this one read fine, so
                // reading the whole text stops at this one.
                let positioned = if single {
                    serde_json::from_str::<RawCase>(text).err()
                } else {
                    serde_json::from_str::<RawFile>(text).err()
                };
                let (line, column, message) = match positioned {
                    Some(p) => (Some(p.line()), Some(p.column()), bare_message(&p)),
                    None => (None, None, bare_message(&e)),
                };
                GlError::Case {
                    index,
                    name: name.clone(),
                    key: None,
                    line,
                    column,
                    message,
                }
            })?;
            if need_vertices && raw.vertices.is_none() {
                // serde's own "missing field" error, with its position, as when the key was
                // required by the type.
                let positioned = if single {
                    serde_json::from_str::<NeedsVertices>(text).err()
                } else {
                    serde_json::from_str::<NeedsVerticesFile>(text).err()
                };
                let (line, column, message) = positioned.map_or_else(
                    || (None, None, "missing field `vertices`".to_owned()),
                    |p| (Some(p.line()), Some(p.column()), bare_message(&p)),
                );
                return Err(GlError::Case {
                    index,
                    name,
                    key: Some("vertices".to_owned()),
                    line,
                    column,
                    message,
                });
            }
            validate(index, raw, need_vertices)
        })
        .collect()
}

/// serde_json's message without its " at line L column C" suffix.
fn bare_message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let suffix = format!(" at line {} column {}", e.line(), e.column());
    s.strip_suffix(&suffix).unwrap_or(&s).to_owned()
}

// ---- validation: GL's defaults and GL_INVALID_VALUE ----

struct Cx {
    index: usize,
    name: Option<String>,
}

impl Cx {
    fn err(&self, key: &str, message: String) -> GlError {
        GlError::Case {
            index: self.index,
            name: self.name.clone(),
            key: Some(key.to_owned()),
            line: None,
            column: None,
            message,
        }
    }

    /// A JSON number as GL's float; it must stay finite in f32.
    fn num(&self, x: f64, key: &str) -> Result<f32, GlError> {
        #[allow(clippy::cast_possible_truncation)] // GL takes floats
        let f = x as f32;
        if f.is_finite() {
            Ok(f)
        } else {
            Err(self.err(
                key,
                format!("{key} must be finite as a 32-bit float, got {x}"),
            ))
        }
    }

    fn vec<const N: usize>(
        &self,
        v: Option<[f64; N]>,
        default: [f32; N],
        key: &str,
    ) -> Result<[f32; N], GlError> {
        let Some(v) = v else { return Ok(default) };
        let mut out = [0.0; N];
        for (i, x) in v.into_iter().enumerate() {
            out[i] = self.num(x, &format!("{key}[{i}]"))?;
        }
        Ok(out)
    }

    fn scalar(&self, v: Option<f64>, default: f32, key: &str) -> Result<f32, GlError> {
        v.map_or(Ok(default), |x| self.num(x, key))
    }

    fn material(&self, raw: Option<RawMaterial>, key: &str) -> Result<GlMaterial, GlError> {
        let d = GlMaterial::default();
        let Some(m) = raw else { return Ok(d) };
        let k = |s: &str| format!("{key}.{s}");
        let shininess = self.scalar(m.shininess, d.shininess, &k("shininess"))?;
        if !(0.0..=GL_MAX_EXPONENT).contains(&shininess) {
            return Err(self.err(
                &k("shininess"),
                format!(
                    "{} = {} is outside [0, {GL_MAX_EXPONENT}] (GL_INVALID_VALUE)",
                    k("shininess"),
                    show(m.shininess)
                ),
            ));
        }
        Ok(GlMaterial {
            ambient: self.vec(m.ambient, d.ambient, &k("ambient"))?,
            diffuse: self.vec(m.diffuse, d.diffuse, &k("diffuse"))?,
            specular: self.vec(m.specular, d.specular, &k("specular"))?,
            emission: self.vec(m.emission, d.emission, &k("emission"))?,
            shininess,
        })
    }

    fn light(&self, raw: RawLight, i: usize) -> Result<GlLight, GlError> {
        let d = GlLight::default_for(i);
        let k = |s: &str| format!("lights[{i}].{s}");
        let l = GlLight {
            position: self.vec(raw.position, d.position, &k("position"))?,
            ambient: self.vec(raw.ambient, d.ambient, &k("ambient"))?,
            diffuse: self.vec(raw.diffuse, d.diffuse, &k("diffuse"))?,
            specular: self.vec(raw.specular, d.specular, &k("specular"))?,
            spot_direction: self.vec(raw.spot_direction, d.spot_direction, &k("spot_direction"))?,
            spot_exponent: self.scalar(raw.spot_exponent, d.spot_exponent, &k("spot_exponent"))?,
            spot_cutoff: self.scalar(raw.spot_cutoff, d.spot_cutoff, &k("spot_cutoff"))?,
            constant_attenuation: self.scalar(
                raw.constant_attenuation,
                d.constant_attenuation,
                &k("constant_attenuation"),
            )?,
            linear_attenuation: self.scalar(
                raw.linear_attenuation,
                d.linear_attenuation,
                &k("linear_attenuation"),
            )?,
            quadratic_attenuation: self.scalar(
                raw.quadratic_attenuation,
                d.quadratic_attenuation,
                &k("quadratic_attenuation"),
            )?,
        };
        if !(0.0..=GL_MAX_EXPONENT).contains(&l.spot_exponent) {
            return Err(self.err(
                &k("spot_exponent"),
                format!(
                    "{} = {} is outside [0, {GL_MAX_EXPONENT}] (GL_INVALID_VALUE)",
                    k("spot_exponent"),
                    show(raw.spot_exponent)
                ),
            ));
        }
        let c = l.spot_cutoff;
        if !((0.0..=90.0).contains(&c) || c == 180.0) {
            return Err(self.err(
                &k("spot_cutoff"),
                format!(
                    "{} = {} is outside [0, 90] and not 180 (GL_INVALID_VALUE)",
                    k("spot_cutoff"),
                    show(raw.spot_cutoff)
                ),
            ));
        }
        for (name, value, given) in [
            (
                "constant_attenuation",
                l.constant_attenuation,
                raw.constant_attenuation,
            ),
            (
                "linear_attenuation",
                l.linear_attenuation,
                raw.linear_attenuation,
            ),
            (
                "quadratic_attenuation",
                l.quadratic_attenuation,
                raw.quadratic_attenuation,
            ),
        ] {
            if value < 0.0 {
                return Err(self.err(
                    &k(name),
                    format!(
                        "{} = {} is negative (GL_INVALID_VALUE)",
                        k(name),
                        show(given)
                    ),
                ));
            }
        }
        Ok(l)
    }

    fn fog(&self, raw: RawFog) -> Result<GlFog, GlError> {
        let d = GlFog::default();
        let f = GlFog {
            mode: raw.mode.unwrap_or(d.mode),
            start: self.scalar(raw.start, d.start, "fog.start")?,
            end: self.scalar(raw.end, d.end, "fog.end")?,
            density: self.scalar(raw.density, d.density, "fog.density")?,
            color: self.vec(raw.color, d.color, "fog.color")?,
        };
        if f.density < 0.0 {
            return Err(self.err(
                "fog.density",
                format!(
                    "fog.density = {} is negative (GL_INVALID_VALUE)",
                    show(raw.density)
                ),
            ));
        }
        Ok(f)
    }

    fn vertex(&self, raw: RawVertex, i: usize, normalize: bool) -> Result<Vertex, GlError> {
        let k = |s: &str| format!("vertices[{i}].{s}");
        let position = self.vec(Some(raw.position), [0.0; 3], &k("position"))?;
        let normal = self.vec(raw.normal, [0.0, 0.0, 1.0], &k("normal"))?;
        let color = self.vec(raw.color, [1.0; 4], &k("color"))?;
        if normalize && glam::Vec3A::from(normal).normalize_or_zero() == glam::Vec3A::ZERO {
            return Err(self.err(
                &k("normal"),
                format!(
                    "{} is the zero vector (or too short to normalize): lighting is undefined",
                    k("normal")
                ),
            ));
        }
        Ok(Vertex {
            position,
            normal,
            side: raw.side.unwrap_or_default(),
            color,
        })
    }

    fn modelview(&self, raw: Option<[f64; 16]>) -> Result<Option<Matrix>, GlError> {
        let Some(raw) = raw else { return Ok(None) };
        let m: Matrix = self.vec(Some(raw), [0.0; 16], "modelview")?;
        if m[3] != 0.0 || m[7] != 0.0 || m[11] != 0.0 || m[15] != 1.0 {
            return Err(self.err(
                "modelview",
                format!(
                    "modelview's last row is ({}, {}, {}, {}), not (0, 0, 0, 1): only affine \
                     modelview matrices are taken (the list is column-major, as glLoadMatrixf)",
                    m[3], m[7], m[11], m[15]
                ),
            ));
        }
        let upper =
            glam::Mat3::from_cols_slice(&[m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]]);
        let det = upper.determinant();
        if det == 0.0 || !upper.inverse().is_finite() {
            return Err(self.err(
                "modelview",
                "modelview's upper 3 × 3 is singular: normals cannot be transformed (§2.11.3)"
                    .to_owned(),
            ));
        }
        Ok(Some(m))
    }
}

/// A given number as JSON writes it (integers without ".0", like the input).
fn show(x: Option<f64>) -> String {
    x.map_or_else(String::new, |x| {
        serde_json::Number::from_f64(x).map_or_else(|| x.to_string(), |n| n.to_string())
    })
    .trim_end_matches(".0")
    .to_owned()
}

fn validate(index: usize, raw: RawCase, need_vertices: bool) -> Result<Case, GlError> {
    let cx = Cx {
        index,
        name: raw.name.clone(),
    };
    let lm_default = LightModel::default();
    let light_model = match raw.light_model {
        None => lm_default,
        Some(lm) => LightModel {
            ambient: cx.vec(lm.ambient, lm_default.ambient, "light_model.ambient")?,
            local_viewer: lm.local_viewer.unwrap_or(lm_default.local_viewer),
            two_side: lm.two_side.unwrap_or(lm_default.two_side),
            separate_specular: lm.separate_specular.unwrap_or(lm_default.separate_specular),
        },
    };
    let material = cx.material(raw.material, "material")?;
    let back_material = match raw.back_material {
        None => material,
        Some(m) => cx.material(Some(m), "back_material")?,
    };
    let raw_lights = raw.lights.unwrap_or_default();
    if raw_lights.len() > MAX_LIGHTS {
        return Err(cx.err(
            "lights",
            format!(
                "lights has {} entries; GL_MAX_LIGHTS is {MAX_LIGHTS}",
                raw_lights.len()
            ),
        ));
    }
    let lights = raw_lights
        .into_iter()
        .enumerate()
        .map(|(i, l)| cx.light(l, i))
        .collect::<Result<Vec<_>, _>>()?;
    let fog = raw.fog.map(|f| cx.fog(f)).transpose()?;
    let modelview = cx.modelview(raw.modelview)?;
    let normalize = raw.normalize.unwrap_or(true);
    let rescale_normal = raw.rescale_normal.unwrap_or(false);
    let color_material = raw.color_material.map(|c| ColorMaterial {
        face: c.face.unwrap_or_default(),
        mode: c.mode.unwrap_or_default(),
    });
    let raw_vertices = match raw.vertices {
        Some(v) => v,
        None if need_vertices => {
            return Err(cx.err("vertices", "vertices is required".to_owned()));
        }
        None => Vec::new(),
    };
    if need_vertices && raw_vertices.is_empty() {
        return Err(cx.err("vertices", "vertices must be a non-empty list".to_owned()));
    }
    let vertices = raw_vertices
        .into_iter()
        .enumerate()
        .map(|(i, v)| cx.vertex(v, i, normalize))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Case {
        name: raw.name.unwrap_or_else(|| format!("case {index}")),
        light_model,
        material,
        back_material,
        lights,
        fog,
        modelview,
        normalize,
        rescale_normal,
        color_material,
        vertices,
    })
}
