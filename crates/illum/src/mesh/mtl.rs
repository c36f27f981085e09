//! Reader of Wavefront MTL material libraries.
//!
//! Knows every statement of the MTL spec (`newmtl`, `Ka`, `Kd`, `Ks`, `Tf`, `illum`, `d`, `Ns`,
//! `sharpness`, `Ni`, the texture maps `map_Ka`, `map_Kd`, `map_Ks`, `map_Ns`, `map_d`,
//! `map_aat`, `decal`, `disp`, `bump`, `refl`) and the common extensions (`Ke`, `map_Ke`,
//! `map_bump`, `Tr`, `Kt`, and the PBR set `Pr`, `Pm`, `Ps`, `Pc`, `Pcr`, `aniso`, `anisor`,
//! `norm` (a normal map), `map_Pr`, ...). Statement names are matched without regard to case (`map_Bump`,
//! `map_kd` and `KD` are all seen in the wild). Every error names the file, line and column.

use super::error::{parse_f32, shown, Line, MeshError, Source, Token, Warnings};

/// One material (`newmtl`) of an MTL file.
///
/// A colour or value the file does not give is `None`; what a renderer does then is its own
/// choice. When a statement is repeated, the last one wins.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MtlMaterial {
    /// The name: the rest of the `newmtl` line, trimmed (it may contain spaces).
    pub name: String,
    /// Ambient colour (`Ka`).
    pub ka: Option<[f32; 3]>,
    /// Diffuse colour (`Kd`).
    pub kd: Option<[f32; 3]>,
    /// Specular colour (`Ks`).
    pub ks: Option<[f32; 3]>,
    /// Emissive colour (`Ke`).
    pub ke: Option<[f32; 3]>,
    /// Transmission filter (`Tf`; `Kt`, an alias some exporters write, when there is no `Tf`).
    pub tf: Option<[f32; 3]>,
    /// Specular exponent (`Ns`).
    pub ns: Option<f32>,
    /// Index of refraction (`Ni`).
    pub ni: Option<f32>,
    /// Dissolve (`d`, or `d -halo`): 1 is opaque. See [`MtlMaterial::opacity`].
    pub d: Option<f32>,
    /// Transparency (`Tr`). See [`MtlMaterial::opacity`].
    pub tr: Option<f32>,
    /// Illumination model (`illum`), 0 to 10.
    pub illum: Option<u32>,
    /// Texture maps: (statement as written, the rest of the line with its options and file
    /// name), e.g. `("map_Kd", "-s 1 1 1 tex.png")`. For `map_Ka`, `map_Kd`, `map_Ks`, `map_Ke`,
    /// `map_Ns`, `map_d`, `map_bump`, `bump`, `norm`, `disp`, `decal` and `refl`. A file name may
    /// contain spaces. The options of every map were checked when the file was read
    /// ([`parse_map_statement`](crate::texture::parse_map_statement)).
    pub maps: Vec<(String, String)>,
    /// Each of [`maps`](Self::maps) read: its line (1-based) and its options and file name.
    pub map_statements: Vec<(usize, crate::texture::MapStatement)>,
    /// Every other statement, as (statement as written, rest of the line): the PBR extensions
    /// (`Pr`, `Pm`, `Ps`, `Pc`, `Pcr`, `aniso`, `anisor`, `map_Pr` and other `map_*`),
    /// `sharpness`, `map_aat`, the `spectral` form of a colour (e.g. `("Kd", "spectral
    /// s.rfl 1")`, the colour itself left `None`), `d -halo` (also stored in [`d`](Self::d)),
    /// and unknown statements (which also give a warning when read through an OBJ file).
    pub other: Vec<(String, String)>,
    /// The file of the `newmtl` statement.
    pub file: String,
    /// The line of the `newmtl` statement (1-based).
    pub line: usize,
}

impl MtlMaterial {
    /// The opacity, in [0, 1]: `d` when given; otherwise `1 − Tr` when `Tr` is given;
    /// otherwise 1 (opaque). Values outside [0, 1] are clamped.
    ///
    /// `d` wins over `Tr` when both are present: the MTL spec defines `d` (dissolve, 1 =
    /// opaque); `Tr` is a later alias that some exporters write as 1 − d and others as d, so
    /// when both are given, `d` is the unambiguous one.
    pub fn opacity(&self) -> f32 {
        let opacity = match (self.d, self.tr) {
            (Some(d), _) => d,
            (None, Some(tr)) => 1.0 - tr,
            (None, None) => 1.0,
        };
        opacity.clamp(0.0, 1.0)
    }
}

/// Parses MTL text; `file` names it in errors and in each material's [`MtlMaterial::file`].
///
/// Colours (`Ka`, `Kd`, `Ks`, `Ke`, `Tf`) take one number (a grey: `Kd 0.5`), three
/// (`Kd 1 0.5 0`), `spectral file.rfl [factor]` (kept in [`MtlMaterial::other`]; the colour is
/// left `None`) or `xyz x [y z]`: a CIE 1931 XYZ colour, converted to linear sRGB (D65 white)
/// with the matrix of IEC 61966-2-1
///
/// ```text
/// R =  3.2406 X − 1.5372 Y − 0.4986 Z
/// G = −0.9689 X + 1.8758 Y + 0.0415 Z
/// B =  0.0557 X − 0.2040 Y + 1.0570 Z
/// ```
///
/// and not clamped (a colour outside the sRGB gamut has a negative component); `xyz x` means
/// x = y = z. `d` takes one number, optionally after `-halo`; `Ns`, `Ni`, `Tr` and `sharpness`
/// one number; `illum` an integer from 0 to 10. A map statement takes the rest of its line (at
/// least a file name). A statement before the first `newmtl` is an error; so are malformed
/// numbers, NaN and infinity. Unknown statements are kept in [`MtlMaterial::other`].
///
/// ```
/// use illum::mesh::mtl::parse_mtl;
///
/// let text = "newmtl red plastic\n\
///             Kd 0.8 0.1 0.1\n\
///             Ks 0.5\n\
///             Ns 32\n\
///             Tr 0.25\n\
///             map_Kd -s 2 2 1 red plastic.png\n";
/// let materials = parse_mtl("plastic.mtl", text)?;
/// let m = &materials[0];
/// assert_eq!(m.name, "red plastic");
/// assert_eq!(m.ks, Some([0.5, 0.5, 0.5])); // one value is a grey
/// assert_eq!(m.opacity(), 0.75);
/// assert_eq!(m.maps, [("map_Kd".to_string(), "-s 2 2 1 red plastic.png".to_string())]);
///
/// let err = parse_mtl("bad.mtl", "newmtl a\n  illum 12\n").unwrap_err();
/// assert_eq!(
///     err.to_string(),
///     "bad.mtl:2:9: `illum` takes an integer from 0 to 10 (the MTL illumination models); \
///      found `12`"
/// );
/// # Ok::<(), illum::mesh::MeshError>(())
/// ```
pub fn parse_mtl(file: &str, text: &str) -> Result<Vec<MtlMaterial>, MeshError> {
    parse_mtl_with_warnings(file, text).map(|(materials, _)| materials)
}

/// [`parse_mtl`], also returning a `file:line: message` warning for each unknown statement.
pub(crate) fn parse_mtl_with_warnings(
    file: &str,
    text: &str,
) -> Result<(Vec<MtlMaterial>, Vec<String>), MeshError> {
    let mut materials: Vec<MtlMaterial> = Vec::new();
    // Per material: the `Kt` colour, and whether `Tf` was given (`Tf` wins over `Kt`).
    let mut transmission: Vec<(Option<[f32; 3]>, bool)> = Vec::new();
    let mut warnings = Warnings::default();
    let mut source = Source::new(file, text);
    while let Some(line) = source.next_line() {
        let mut tokens = line.tokens();
        let Some(keyword) = tokens.next() else {
            continue;
        };
        let lower = keyword.s.to_ascii_lowercase();
        if lower == "newmtl" {
            let name = line.rest_after(keyword);
            if name.s.is_empty() {
                return Err(line.error(keyword.end(), "`newmtl` expects a material name after it"));
            }
            materials.push(MtlMaterial {
                name: name.s.to_owned(),
                file: file.to_owned(),
                line: line.number(),
                ..MtlMaterial::default()
            });
            transmission.push((None, false));
            continue;
        }
        let (Some(m), Some(trans)) = (materials.last_mut(), transmission.last_mut()) else {
            return Err(line.error(
                keyword.off,
                format!(
                    "`{}` before the first `newmtl`: every MTL statement belongs to a material, \
                     so the file must start with `newmtl name`",
                    shown(keyword.s)
                ),
            ));
        };
        let rest = line.rest_after(keyword);
        let values: Vec<Token<'_>> = tokens.collect();
        let keep = |list: &mut Vec<(String, String)>| {
            list.push((keyword.s.to_owned(), rest.s.to_owned()));
        };
        match lower.as_str() {
            "ka" | "kd" | "ks" | "ke" | "tf" | "kt" => {
                let colour = match colour(&line, keyword, &values)? {
                    Some(c) => Some(c),
                    None => {
                        keep(&mut m.other);
                        None
                    }
                };
                match lower.as_str() {
                    "ka" => m.ka = colour,
                    "kd" => m.kd = colour,
                    "ks" => m.ks = colour,
                    "ke" => m.ke = colour,
                    "tf" => {
                        m.tf = colour;
                        trans.1 = true;
                    }
                    _ => trans.0 = colour,
                }
            }
            "ns" => m.ns = Some(one_number(&line, keyword, &values)?),
            "ni" => m.ni = Some(one_number(&line, keyword, &values)?),
            "tr" => m.tr = Some(one_number(&line, keyword, &values)?),
            "d" => {
                let halo = values
                    .first()
                    .is_some_and(|t| t.s.eq_ignore_ascii_case("-halo"));
                let start = usize::from(halo);
                m.d = Some(one_number(&line, keyword, &values[start..])?);
                if halo {
                    keep(&mut m.other);
                }
            }
            "sharpness" => {
                one_number(&line, keyword, &values)?;
                keep(&mut m.other);
            }
            "illum" => m.illum = Some(illum(&line, keyword, &values)?),
            "map_ka" | "map_kd" | "map_ks" | "map_ke" | "map_ns" | "map_d" | "map_bump"
            | "bump" | "norm" | "disp" | "decal" | "refl" => {
                if rest.s.is_empty() {
                    return Err(line.error(
                        keyword.end(),
                        format!(
                            "`{}` expects a file name, optionally after options such as \
                             `-s 1 1 1`",
                            keyword.s
                        ),
                    ));
                }
                let statement = crate::texture::parse_map_statement(rest.s)
                    .map_err(|(at, message)| line.error(rest.off + at, message))?;
                for (_, message) in &statement.warnings {
                    warnings.push(|| line.warning(&format!("`{}`: {message}", keyword.s)));
                }
                keep(&mut m.maps);
                m.map_statements.push((line.number(), statement));
            }
            "pr" | "pm" | "ps" | "pc" | "pcr" | "aniso" | "anisor" | "map_aat" => {
                keep(&mut m.other)
            }
            s if s.starts_with("map_") => keep(&mut m.other),
            _ => {
                keep(&mut m.other);
                warnings.push(|| {
                    line.warning(&format!(
                        "unknown MTL statement `{}` kept in the material's `other` list",
                        shown(keyword.s)
                    ))
                });
            }
        }
    }
    for (m, (kt, tf_given)) in materials.iter_mut().zip(transmission) {
        if !tf_given {
            m.tf = kt;
        }
    }
    Ok((materials, warnings.finish()))
}

const COLOUR_FORMS: &str =
    "1 number (a grey), 3 numbers (r g b), `spectral file.rfl [factor]` or `xyz x [y z]`";

/// A colour statement's value: `Some` for the numeric and `xyz` forms, `None` for `spectral`.
fn colour(
    line: &Line<'_>,
    keyword: Token<'_>,
    values: &[Token<'_>],
) -> Result<Option<[f32; 3]>, MeshError> {
    let Some(first) = values.first() else {
        return Err(line.error(
            keyword.end(),
            format!("`{}` expects a colour: {COLOUR_FORMS}", keyword.s),
        ));
    };
    if first.s.eq_ignore_ascii_case("spectral") {
        match &values[1..] {
            [] => {
                return Err(line.error(
                    first.end(),
                    format!(
                        "`{} spectral` expects a spectral curve file name, optionally followed \
                         by a factor",
                        keyword.s
                    ),
                ))
            }
            [.., factor] if values.len() > 2 && factor.s.parse::<f32>().is_ok() => {
                parse_f32(line, *factor, keyword.s)?;
            }
            _ => {}
        }
        return Ok(None);
    }
    if first.s.eq_ignore_ascii_case("xyz") {
        let [x, y, z] = rgb(line, keyword, first.end(), &values[1..])?;
        let rgb = [
            3.2406 * x - 1.5372 * y - 0.4986 * z,
            -0.9689 * x + 1.8758 * y + 0.0415 * z,
            0.0557 * x - 0.2040 * y + 1.0570 * z,
        ];
        if !rgb.iter().all(|c| c.is_finite()) {
            return Err(line.error(
                values[1].off,
                format!(
                    "`{} xyz`: the colour is too large to convert to RGB in 32-bit floats",
                    keyword.s
                ),
            ));
        }
        return Ok(Some(rgb));
    }
    rgb(line, keyword, keyword.end(), values).map(Some)
}

/// One number (replicated) or three.
fn rgb(
    line: &Line<'_>,
    keyword: Token<'_>,
    end: usize,
    values: &[Token<'_>],
) -> Result<[f32; 3], MeshError> {
    match values {
        [] => Err(line.error(
            end,
            format!("`{}` expects a colour: {COLOUR_FORMS}", keyword.s),
        )),
        [v] => {
            let v = parse_f32(line, *v, keyword.s)?;
            Ok([v; 3])
        }
        [r, g, b] => Ok([
            parse_f32(line, *r, keyword.s)?,
            parse_f32(line, *g, keyword.s)?,
            parse_f32(line, *b, keyword.s)?,
        ]),
        [a, b] => {
            parse_f32(line, *a, keyword.s)?;
            parse_f32(line, *b, keyword.s)?;
            Err(line.error(
                b.end(),
                format!(
                    "`{}` expects a colour: {COLOUR_FORMS}; found 2 numbers",
                    keyword.s
                ),
            ))
        }
        [_, _, _, extra, ..] => Err(line.error(
            extra.off,
            format!(
                "`{}` expects a colour: {COLOUR_FORMS}; unexpected `{}` after 3 values",
                keyword.s,
                shown(extra.s)
            ),
        )),
    }
}

fn one_number(line: &Line<'_>, keyword: Token<'_>, values: &[Token<'_>]) -> Result<f32, MeshError> {
    match values {
        [] => Err(line.error(keyword.end(), format!("`{}` expects a number", keyword.s))),
        [v] => parse_f32(line, *v, keyword.s),
        [_, extra, ..] => Err(line.error(
            extra.off,
            format!(
                "`{}` takes one number; unexpected `{}`",
                keyword.s,
                shown(extra.s)
            ),
        )),
    }
}

fn illum(line: &Line<'_>, keyword: Token<'_>, values: &[Token<'_>]) -> Result<u32, MeshError> {
    const EXPECTED: &str = "an integer from 0 to 10 (the MTL illumination models)";
    match values {
        [] => Err(line.error(keyword.end(), format!("`{}` takes {EXPECTED}", keyword.s))),
        [v] => match v.s.parse::<u32>() {
            Ok(n) if n <= 10 => Ok(n),
            _ => Err(line.error(
                v.off,
                format!("`{}` takes {EXPECTED}; found `{}`", keyword.s, shown(v.s)),
            )),
        },
        [_, extra, ..] => Err(line.error(
            extra.off,
            format!(
                "`{}` takes one value, {EXPECTED}; unexpected `{}`",
                keyword.s,
                shown(extra.s)
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(text: &str) -> MtlMaterial {
        let mut m = parse_mtl("t.mtl", text).unwrap();
        assert_eq!(m.len(), 1);
        m.remove(0)
    }

    fn err(text: &str) -> String {
        match parse_mtl("t.mtl", text) {
            Ok(_) => panic!("expected an error for {text:?}"),
            Err(e) => e.to_string(),
        }
    }

    fn pair(a: &str, b: &str) -> (String, String) {
        (a.to_owned(), b.to_owned())
    }

    #[test]
    fn every_scalar_and_colour() {
        let m = one(
            "newmtl  brushed metal  \nKa 0.1 0.2 0.3\nKd 0.5\nKs 1 1 1\nKe 0 0 0.5\n\
             Tf 0.9 0.8 0.7\nNs 96.078\nNi 1.45\nd 0.5\nTr 0.25\nillum 7\nsharpness 60\n",
        );
        assert_eq!(m.name, "brushed metal");
        assert_eq!((m.file.as_str(), m.line), ("t.mtl", 1));
        assert_eq!(m.ka, Some([0.1, 0.2, 0.3]));
        assert_eq!(m.kd, Some([0.5; 3]), "one value is a grey");
        assert_eq!(m.ks, Some([1.0; 3]));
        assert_eq!(m.ke, Some([0.0, 0.0, 0.5]));
        assert_eq!(m.tf, Some([0.9, 0.8, 0.7]));
        assert_eq!(
            (m.ns, m.ni, m.d, m.tr),
            (Some(96.078), Some(1.45), Some(0.5), Some(0.25))
        );
        assert_eq!(m.illum, Some(7));
        assert_eq!(m.other, [pair("sharpness", "60")]);
        assert!(m.maps.is_empty());
    }

    #[test]
    fn opacity_prefers_d_over_tr() {
        let op = |t: &str| one(&format!("newmtl m\n{t}")).opacity();
        assert_eq!(op(""), 1.0);
        assert_eq!(op("d 0.75\nTr 0.5\n"), 0.75);
        assert_eq!(op("Tr 0.5\nd 0.75\n"), 0.75);
        assert_eq!(op("Tr 0.2\n"), 0.8);
        assert_eq!(op("d -halo 0.3\n"), 0.3);
        assert_eq!(op("d 1.5\n"), 1.0);
        assert_eq!(op("Tr 2\n"), 0.0);
        let m = one("newmtl m\nd -halo 0.3\n");
        assert_eq!(m.other, [pair("d", "-halo 0.3")]);
    }

    #[test]
    fn spectral_and_xyz_colours() {
        let m = one(
            "newmtl m\nKd 1 1 1\nKd spectral ident.rfl 0.5\nKs spectral s.rfl\n\
                     Ka xyz 0.9505 1.0 1.089\nTf xyz 0.5\n",
        );
        assert_eq!((m.kd, m.ks), (None, None));
        assert_eq!(
            m.other,
            [
                pair("Kd", "spectral ident.rfl 0.5"),
                pair("Ks", "spectral s.rfl")
            ]
        );
        let white = m.ka.unwrap();
        assert!(
            white.iter().all(|c| (c - 1.0).abs() < 2e-3),
            "D65 white is RGB 1: {white:?}"
        );
        let [r, g, b] = m.tf.unwrap();
        assert!((r - 0.5 * (3.2406 - 1.5372 - 0.4986)).abs() < 1e-6);
        assert!((g - 0.5 * (-0.9689 + 1.8758 + 0.0415)).abs() < 1e-6);
        assert!((b - 0.5 * (0.0557 - 0.2040 + 1.0570)).abs() < 1e-6);
        assert!(err("newmtl m\nKd spectral").starts_with("t.mtl:2:12: `Kd spectral` expects"));
        assert!(err("newmtl m\nKd spectral a.rfl nan").starts_with("t.mtl:2:19: `Kd`: `nan`"));
        // Columns count characters, not bytes.
        assert!(err("newmtl m\nKd spectral ä.rfl nan").starts_with("t.mtl:2:19: "));
        assert!(err("newmtl m\nKd xyz 1 2").starts_with("t.mtl:2:11: `Kd` expects a colour"));
        assert!(err("newmtl m\nKd xyz 3e38 0 0").contains("too large to convert"));
    }

    #[test]
    fn colour_errors() {
        assert!(err("newmtl m\nKd").starts_with("t.mtl:2:3: `Kd` expects a colour: 1 number"));
        assert!(err("newmtl m\nKd 1 1").ends_with("found 2 numbers"));
        assert!(err("newmtl m\nKd 1 1").starts_with("t.mtl:2:7: "));
        assert!(err("newmtl m\nKd 1 1 1 1").starts_with("t.mtl:2:10: `Kd` expects a colour"));
        assert!(
            err("newmtl m\nKd 1 x 1").starts_with("t.mtl:2:6: `Kd`: expected a number, found `x`")
        );
        assert!(err("newmtl m\nKs 1 1 inf").starts_with("t.mtl:2:8: `Ks`: `inf` is not a finite"));
    }

    #[test]
    fn scalar_and_illum_errors() {
        assert!(err("newmtl m\nNs").starts_with("t.mtl:2:3: `Ns` expects a number"));
        assert!(
            err("newmtl m\nNs 1 2").starts_with("t.mtl:2:6: `Ns` takes one number; unexpected `2`")
        );
        assert!(err("newmtl m\nd -halo").starts_with("t.mtl:2:2: `d` expects a number"));
        assert!(err("newmtl m\nNi 1e39").contains("too large"));
        for bad in ["11", "-1", "2.0", "two"] {
            assert_eq!(
                err(&format!("newmtl m\nillum {bad}")),
                format!(
                    "t.mtl:2:7: `illum` takes an integer from 0 to 10 (the MTL illumination \
                     models); found `{bad}`"
                )
            );
        }
        for good in 0..=10 {
            assert_eq!(one(&format!("newmtl m\nillum {good}")).illum, Some(good));
        }
        assert!(err("newmtl m\nillum 1 2").starts_with("t.mtl:2:9: `illum` takes one value"));
    }

    #[test]
    fn maps_keep_options_and_names_with_spaces() {
        let m = one(
            "newmtl m\nmap_Ka -clamp on amb.jpg\nmap_Kd -s 1 1 1 -o 0 0 0 my tex.png\n\
             map_Ks spec.png\nmap_Ke glow.png\nmap_Ns -mm 0 1 ns.png\nmap_d -imfchan m a.png\n\
             map_Bump -bm 2 b.png\nbump bump.png\ndisp -type sphere d.png\ndecal dec.png\n\
             refl -type cube_top r.png\nmap_aat on\nnorm -bm 3 n.png\nmap_Pr rough.png\n",
        );
        let statements: Vec<_> = m.maps.iter().map(|(s, _)| s.as_str()).collect();
        assert_eq!(
            statements,
            [
                "map_Ka", "map_Kd", "map_Ks", "map_Ke", "map_Ns", "map_d", "map_Bump", "bump",
                "disp", "decal", "refl", "norm"
            ]
        );
        assert_eq!(m.maps[1].1, "-s 1 1 1 -o 0 0 0 my tex.png");
        assert_eq!(
            m.other,
            [pair("map_aat", "on"), pair("map_Pr", "rough.png")]
        );
        assert!(err("newmtl m\nmap_Kd   ").starts_with("t.mtl:2:7: `map_Kd` expects a file name"));
    }

    #[test]
    fn structure() {
        assert_eq!(
            err("# header\n\nKd 1 1 1\nnewmtl m\n"),
            "t.mtl:3:1: `Kd` before the first `newmtl`: every MTL statement belongs to a \
             material, so the file must start with `newmtl name`"
        );
        assert!(err("newmtl\n").starts_with("t.mtl:1:7: `newmtl` expects a material name"));
        let all = parse_mtl(
            "t.mtl",
            "\u{feff}  newmtl a\r\n\tKd 1 0 0\r\n   newmtl b c\r\nNEWMTL d\n",
        )
        .unwrap();
        let names: Vec<_> = all.iter().map(|m| (m.name.as_str(), m.line)).collect();
        assert_eq!(names, [("a", 1), ("b c", 3), ("d", 4)]);
        assert_eq!(all[0].kd, Some([1.0, 0.0, 0.0]));
        assert!(parse_mtl("t.mtl", "").unwrap().is_empty());
        assert!(parse_mtl("t.mtl", "# only a comment\n").unwrap().is_empty());
    }

    #[test]
    fn case_aliases_pbr_and_unknown_statements() {
        let (all, warnings) = parse_mtl_with_warnings(
            "t.mtl",
            "newmtl m\nKD 1 1 1\nkt 0.1 0.2 0.3\nPr 0.2\nPm 0.3\nPs 0.4\nPc 0.5\nPcr 0.6\n\
             aniso 0.7\nanisor 0.8\nVendorThing 1 2\nnewmtl n\nTf 1 1 1\nKt 0 0 0\n",
        )
        .unwrap();
        let m = &all[0];
        assert_eq!(m.kd, Some([1.0; 3]));
        assert_eq!(m.tf, Some([0.1, 0.2, 0.3]), "`Kt` stands in for `Tf`");
        assert_eq!(all[1].tf, Some([1.0; 3]), "`Tf` wins over `Kt`");
        assert_eq!(m.other.len(), 8);
        assert_eq!(m.other[7], pair("VendorThing", "1 2"));
        assert_eq!(
            warnings,
            ["t.mtl:11: unknown MTL statement `VendorThing` kept in the material's `other` list"]
        );
    }

    #[test]
    fn last_statement_wins_and_continuation() {
        let m = one("newmtl m\nKd 1 1 1\nKd 0.25 \\\n 0.5 0.75\n");
        assert_eq!(m.kd, Some([0.25, 0.5, 0.75]));
        assert!(err("newmtl m\nKd 0.25 \\\n 0.5 x").starts_with("t.mtl:3:6: "));
    }
}
