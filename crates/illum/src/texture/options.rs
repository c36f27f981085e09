//! The options of an MTL map statement (`map_Kd -s 2 2 1 -clamp on wood.png`), as the MTL
//! specification lists them, and the scene format's same options.
//!
//! | option | here |
//! |---|---|
//! | `-o u [v [w]]` | offset of the texture coordinates: (u, v) ← (u, v)·s + o |
//! | `-s u [v [w]]` | scale of the texture coordinates (repeats per unit of u, v) |
//! | `-clamp on\|off` | clamp the coordinates to [0, 1] instead of repeating |
//! | `-bm mult` | bump multiplier (bump maps) |
//! | `-imfchan r\|g\|b\|m\|l\|z` | the channel a scalar map reads (`z`: not supported, luminance is read, a warning) |
//! | `-colorspace srgb\|linear` | illum's own: how the file's values decode (default: sRGB for colour maps, linear for data maps) |
//! | `-blendu`, `-blendv`, `-cc`, `-mm`, `-t`, `-texres`, `-boost`, `-type` | parsed, ignored, with a warning |
//!
//! The `w` of `-o` and `-s` (3-D textures) is read and ignored. The file name is the rest of
//! the statement after the options, and may contain spaces.

use super::{Channel, ColorSpace};
use glam::Vec2;

/// The options of one map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapOptions {
    /// `-o`: added to the scaled coordinates.
    pub offset: Vec2,
    /// `-s`: the coordinates' scale.
    pub scale: Vec2,
    /// `-clamp on`: clamp instead of repeat.
    pub clamp: bool,
    /// `-bm`: the bump multiplier.
    pub bump_multiplier: f32,
    /// `-imfchan`: the channel of a scalar map (`None`: the map's default).
    pub channel: Option<Channel>,
    /// `-colorspace`: the decoding (`None`: the map's default).
    pub color_space: Option<ColorSpace>,
}

impl Default for MapOptions {
    fn default() -> MapOptions {
        MapOptions {
            offset: Vec2::ZERO,
            scale: Vec2::ONE,
            clamp: false,
            bump_multiplier: 1.0,
            channel: None,
            color_space: None,
        }
    }
}

/// A map statement's value, read: its options, its file name, and warnings for options that
/// are parsed but not used.
#[derive(Clone, Debug, PartialEq)]
pub struct MapStatement {
    /// The options.
    pub options: MapOptions,
    /// The file name as written.
    pub file: String,
    /// `(byte offset, message)` for each ignored option.
    pub warnings: Vec<(usize, String)>,
}

/// Reads the value of a map statement (what follows `map_Kd`). An error is `(byte offset in
/// text, message)`.
///
/// ```
/// use illum::texture::{parse_map_statement, Channel};
/// use glam::Vec2;
/// let s = parse_map_statement("-s 2 3 1 -o 0.5 0 0 -clamp on -imfchan m my tex.png").unwrap();
/// assert_eq!(s.file, "my tex.png");
/// assert_eq!((s.options.scale, s.options.offset), (Vec2::new(2.0, 3.0), Vec2::new(0.5, 0.0)));
/// assert!(s.options.clamp);
/// assert_eq!(s.options.channel, Some(Channel::M));
/// let e = parse_map_statement("-s two tex.png").unwrap_err();
/// assert_eq!(e, (3, "`-s` takes 1 to 3 numbers; found `two`".to_string()));
/// let w = parse_map_statement("-mm 0 1 -blendu off tex.png").unwrap();
/// assert_eq!(w.warnings.len(), 2);
/// ```
pub fn parse_map_statement(text: &str) -> Result<MapStatement, (usize, String)> {
    let tokens: Vec<(usize, &str)> = split(text);
    let mut options = MapOptions::default();
    let mut warnings = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let (at, t) = tokens[i];
        if !t.starts_with('-') || t.len() < 2 || t[1..].starts_with(|c: char| c.is_ascii_digit()) {
            break;
        }
        let name = t.to_ascii_lowercase();
        i += 1;
        let mut word = |what: &str| -> Result<(usize, &str), (usize, String)> {
            let w = tokens.get(i).copied().ok_or((
                at + t.len(),
                format!("`{t}` expects {what} and then a file name"),
            ))?;
            i += 1;
            Ok(w)
        };
        match name.as_str() {
            "-o" | "-s" | "-t" => {
                let mut v = Vec::new();
                while v.len() < 3 {
                    match tokens.get(i).and_then(|&(_, s)| number(s)) {
                        Some(x) => {
                            v.push(x);
                            i += 1;
                        }
                        None => break,
                    }
                }
                if v.is_empty() {
                    let (p, s) = tokens.get(i).copied().unwrap_or((text.len(), ""));
                    return Err((p, format!("`{t}` takes 1 to 3 numbers; found `{s}`")));
                }
                let uv = Vec2::new(
                    v[0],
                    v.get(1)
                        .copied()
                        .unwrap_or(if name == "-s" { 1.0 } else { 0.0 }),
                );
                match name.as_str() {
                    "-o" => options.offset = uv,
                    "-s" => {
                        if uv.x == 0.0 || uv.y == 0.0 {
                            return Err((
                                at,
                                format!("`-s` must not be 0; found `{} {}`", uv.x, uv.y),
                            ));
                        }
                        options.scale = uv;
                    }
                    _ => warnings.push((at, "`-t` (turbulence) is not supported; ignored".into())),
                }
            }
            "-clamp" | "-blendu" | "-blendv" | "-cc" => {
                let (p, v) = word("`on` or `off`")?;
                let on = match v.to_ascii_lowercase().as_str() {
                    "on" => true,
                    "off" => false,
                    _ => return Err((p, format!("`{t}` takes `on` or `off`; found `{v}`"))),
                };
                match name.as_str() {
                    "-clamp" => options.clamp = on,
                    _ => warnings.push((at, format!("`{t}` is not supported; ignored"))),
                }
            }
            "-bm" | "-boost" | "-texres" => {
                let (p, v) = word("a number")?;
                let x = number(v).ok_or((p, format!("`{t}` takes a number; found `{v}`")))?;
                match name.as_str() {
                    "-bm" => options.bump_multiplier = x,
                    _ => warnings.push((at, format!("`{t}` is not supported; ignored"))),
                }
            }
            "-mm" => {
                for _ in 0..2 {
                    let (p, v) = word("two numbers (base, gain)")?;
                    number(v).ok_or((p, format!("`-mm` takes two numbers; found `{v}`")))?;
                }
                warnings.push((
                    at,
                    "`-mm` (range remapping) is not supported; ignored".into(),
                ));
            }
            "-imfchan" => {
                let (p, v) = word("a channel")?;
                let lower = v.to_ascii_lowercase();
                options.channel = Some(match Channel::from_name(&lower) {
                    Some(c) => c,
                    None if lower == "z" => {
                        warnings.push((
                            p,
                            "`-imfchan z` (depth) is not supported; luminance is read".into(),
                        ));
                        Channel::L
                    }
                    None => {
                        return Err((
                            p,
                            format!("`-imfchan` takes r, g, b, m, l or z; found `{v}`"),
                        ))
                    }
                });
            }
            "-type" => {
                word("a reflection map type")?;
                warnings.push((
                    at,
                    "`-type` (reflection maps) is not supported; ignored".into(),
                ));
            }
            "-colorspace" => {
                let (p, v) = word("`srgb` or `linear`")?;
                options.color_space = Some(
                    ColorSpace::from_name(&v.to_ascii_lowercase()).ok_or_else(|| {
                        (
                            p,
                            format!("`-colorspace` takes `srgb` or `linear`; found `{v}`"),
                        )
                    })?,
                );
            }
            _ => return Err((at, format!("unknown map option `{t}`"))),
        }
    }
    let Some(&(start, _)) = tokens.get(i) else {
        return Err((text.len(), "expected a file name after the options".into()));
    };
    Ok(MapStatement {
        options,
        file: text[start..].trim_end().to_string(),
        warnings,
    })
}

/// Whitespace-separated words with their byte offsets.
fn split(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text.char_indices() {
        match (c.is_whitespace(), start) {
            (true, Some(s)) => {
                out.push((s, &text[s..i]));
                start = None;
            }
            (false, None) => start = Some(i),
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, &text[s..]));
    }
    out
}

fn number(s: &str) -> Option<f32> {
    s.parse::<f32>().ok().filter(|x| x.is_finite())
}
