//! `--set KEY=VALUE`: override any key of a scene by its dotted path, then validate the result
//! exactly as a file is validated.
//!
//! The scene's text is parsed into a TOML table, each override replaces (or adds) one value,
//! and the table is written back to TOML and goes through [`Scene::from_toml_in`], so an
//! override meets the same checks and the same messages as the file. Paths are the file's keys
//! joined by dots: `material.white.n`, `shading.model`, `light.0.position` (an index into an
//! array of tables; `light[0].position`, as error messages write it, works too), and
//! `camera.eye.1` (one element of an array); `*` stands for every key of a table or every entry
//! of an array (`material.*.ks`, `light.*.intensity`).
//!
//! ```
//! use illum::scene::{load_with_overrides, Override};
//! let text = "[[light]]\nkind = \"point\"\nposition = [0, 0, 10]\n\n[material.white]\nn = 3\n";
//! let sets = [
//!     Override::parse("material.white.n=27").unwrap(),
//!     Override::parse("light.0.position=[1, 2, 3]").unwrap(),
//!     Override::parse("shading.model=blinn-phong").unwrap(), // a bare word is a string
//! ];
//! let done = load_with_overrides("s.toml", text, std::path::Path::new("."), &sets).unwrap();
//! assert_eq!(done.scene.materials[0].material.n, 27.0);
//! assert_eq!(done.scene.shading.settings.model, illum_shading::Model::BlinnPhong);
//!
//! let bad = Override::parse("material.white.n=-1").unwrap();
//! let err = load_with_overrides("s.toml", text, std::path::Path::new("."), &[bad]).unwrap_err();
//! assert_eq!(
//!     err.to_string(),
//!     "--set material.white.n=-1: `material.white.n` is -1: expected a number ≥ 0"
//! );
//! ```

use super::{Scene, SceneError};
use miette::{Diagnostic, SourceSpan};
use serde::Deserialize;
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;
use toml::{Table, Value};

/// The text of `scenes/phong-grid.toml`: the built-in scene as a file, for overriding it. (The
/// built-in scene itself is built in code; a test checks that both render the same bytes.)
pub const PHONG_GRID_TOML: &str = include_str!("../../../../scenes/phong-grid.toml");

/// A `--set` argument that cannot be used: the argument, what is wrong and what was expected,
/// with a pointer into the argument.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("--set {}: {message}", headline(arg))]
pub struct SetError {
    /// The argument as given, `KEY=VALUE`.
    pub arg: String,
    /// What is wrong and what was expected.
    pub message: String,
    /// The argument, for the pointer into it.
    #[source_code]
    pub source_code: super::error::Snippet,
    /// The part of the argument pointed at.
    #[label("{label}")]
    pub at: SourceSpan,
    /// A short text under the pointer.
    pub label: String,
}

/// An argument as the headline shows it: whole up to 80 characters, else its first 80 and `…`
/// (the pointer below shows the part that matters).
fn headline(arg: &str) -> String {
    const MAX: usize = 80;
    match arg.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}…", &arg[..i]),
        None => arg.to_owned(),
    }
}

impl SetError {
    fn error(arg: &str, span: Range<usize>, message: impl Into<String>) -> SceneError {
        let message = message.into();
        let label = match message.rfind("expected") {
            Some(i) if message.len() - i <= 70 => message[i..].to_owned(),
            _ => "here".to_owned(),
        };
        let (source_code, at) = super::error::Snippet::around("--set", &Arc::from(arg), span);
        SceneError::Set(Box::new(SetError {
            arg: arg.to_owned(),
            message,
            source_code,
            at,
            label,
        }))
    }
}

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Segment {
    /// A key (`material`, `white`, `n`); digits also index an array (`light.0`).
    Name(String),
    /// `[N]`: an index into an array.
    Index(usize),
    /// `*`: every key of a table (`material.*.ks`: the `ks` of every material).
    Every,
}

/// One override: a key path and the TOML value to put there (or, made by
/// [`Override::remove`], the key to take out).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    arg: String,
    key: String,
    path: Vec<Segment>,
    value: Value,
    remove: bool,
}

impl Override {
    /// Parse `KEY=VALUE`. VALUE is a TOML value (`27`, `0.5`, `true`, `"phong"`, `[1, 2, 3]`,
    /// `{ d0 = 1 }`); a bare word that is not one (`blinn-phong`, `models/teapot.obj`) is taken
    /// as a string.
    ///
    /// ```
    /// use illum::scene::Override;
    /// assert_eq!(Override::parse("light[0].position=[1,2,3]").unwrap().key(), "light[0].position");
    /// let e = Override::parse("shading.model").unwrap_err().to_string();
    /// assert!(e.starts_with("--set shading.model: expected KEY=VALUE"), "{e}");
    /// ```
    ///
    /// # Errors
    /// [`SceneError::Set`] if there is no `=`, the key is not a dotted path or the value is
    /// neither a TOML value nor a bare word.
    pub fn parse(arg: &str) -> Result<Override, SceneError> {
        let Some(eq) = arg.find('=') else {
            return Err(SetError::error(
                arg,
                0..arg.len(),
                "expected KEY=VALUE, e.g. material.white.n=27 or shading.model=blinn-phong",
            ));
        };
        let key = arg[..eq].trim();
        let path = parse_path(key).map_err(|m| SetError::error(arg, 0..eq, m))?;
        let raw = arg[eq + 1..].trim();
        let value_span = eq + 1..arg.len();
        if raw.is_empty() {
            return Err(SetError::error(
                arg,
                value_span,
                "no value after `=`: expected a TOML value, e.g. 27, [1, 2, 3] or blinn-phong",
            ));
        }
        let value = parse_value(raw).map_err(|m| SetError::error(arg, value_span, m))?;
        Ok(Override {
            arg: arg.to_owned(),
            key: key.to_owned(),
            path,
            value,
            remove: false,
        })
    }

    /// An override from a key path and a value already made (what a sweep does for each
    /// frame); its argument reads `KEY=VALUE` with the value written as TOML.
    ///
    /// # Errors
    /// [`SceneError::Set`] if `key` is not a dotted path.
    pub fn new(key: &str, value: Value) -> Result<Override, SceneError> {
        let arg = format!("{key}={value}");
        let path = parse_path(key).map_err(|m| SetError::error(&arg, 0..key.len(), m))?;
        Ok(Override {
            arg,
            key: key.to_owned(),
            path,
            value,
            remove: false,
        })
    }

    /// An override that takes the key at `key` out of the scene, if it is there (a table such
    /// as `depth_cue`, or one key of one); its argument reads `KEY` alone.
    ///
    /// ```
    /// use illum::scene::{apply_overrides, Override};
    /// let text = "[depth_cue]\nfront = 1\nback = 2\n[image]\nwidth = 8\n";
    /// let out = apply_overrides("s.toml", text, &[Override::remove("depth_cue").unwrap()]).unwrap();
    /// assert_eq!(out, "[image]\nwidth = 8\n");
    /// ```
    ///
    /// # Errors
    /// [`SceneError::Set`] if `key` is not a dotted path.
    pub fn remove(key: &str) -> Result<Override, SceneError> {
        let path = parse_path(key).map_err(|m| SetError::error(key, 0..key.len(), m))?;
        Ok(Override {
            arg: key.to_owned(),
            key: key.to_owned(),
            path,
            value: Value::Boolean(false),
            remove: true,
        })
    }

    /// The argument, `KEY=VALUE`.
    #[must_use]
    pub fn arg(&self) -> &str {
        &self.arg
    }

    /// The key path as given.
    #[must_use]
    pub fn key(&self) -> &str {
        &self.key
    }

    /// The value.
    #[must_use]
    pub fn value(&self) -> &Value {
        &self.value
    }

    fn key_span(&self) -> Range<usize> {
        0..self.arg.find('=').unwrap_or(self.arg.len())
    }

    fn value_span(&self) -> Range<usize> {
        self.arg.find('=').map_or(0, |i| i + 1)..self.arg.len()
    }

    fn error(&self, message: impl Into<String>) -> SceneError {
        SetError::error(&self.arg, self.key_span(), message)
    }

    /// Put the value into `table`. Missing tables on the way are created, except a material
    /// (`material.NAME` must exist) and arrays (an index must be in range); the key itself is
    /// added if missing, for validation to accept or reject.
    fn apply(&self, table: &mut Table) -> Result<(), SceneError> {
        let mut root = Value::Table(std::mem::take(table));
        let result = self.apply_in(&mut root);
        if let Value::Table(t) = root {
            *table = t;
        }
        result
    }

    fn apply_in(&self, root: &mut Value) -> Result<(), SceneError> {
        self.apply_from(root, 0)
    }

    /// Apply the path from segment `from` on, `cur` being where segment `from` applies.
    fn apply_from(&self, root: &mut Value, from: usize) -> Result<(), SceneError> {
        let mut cur = root;
        let last = self.path.len() - 1;
        for (i, seg) in self.path.iter().enumerate().skip(from) {
            let here = show_path(&self.path[..i]);
            let next_is_index = self.path.get(i + 1).is_some_and(|s| index_of(s).is_some());
            cur = match cur {
                Value::Array(a) if *seg == Segment::Every && i < last => {
                    if a.is_empty() {
                        return Err(self.error(format!(
                            "`{here}` is empty: `*` needs at least one entry to apply to"
                        )));
                    }
                    for v in a.iter_mut() {
                        self.apply_from(v, i + 1)?;
                    }
                    return Ok(());
                }
                Value::Table(t) if *seg == Segment::Every => {
                    if i == last {
                        return Err(self.error(format!(
                            "`{}` ends at `*`: expected a key after it, e.g. `{here}.*.ks`",
                            self.key
                        )));
                    }
                    if t.is_empty() {
                        return Err(self.error(format!(
                            "`{here}` is empty: `*` needs at least one entry to apply to"
                        )));
                    }
                    for (_, v) in t.iter_mut() {
                        self.apply_from(v, i + 1)?;
                    }
                    return Ok(());
                }
                Value::Table(t) => {
                    let Segment::Name(name) = seg else {
                        return Err(self.error(format!(
                            "`{here}` is a table, not an array: expected a key after `{here}`, not an index"
                        )));
                    };
                    if i == last {
                        if self.remove {
                            t.remove(name);
                        } else {
                            t.insert(name.clone(), self.value.clone());
                        }
                        return Ok(());
                    }
                    if self.remove && !t.contains_key(name) {
                        return Ok(());
                    }
                    if !t.contains_key(name) {
                        if i == 1 && matches!(&self.path[0], Segment::Name(m) if m == "material") {
                            let known: Vec<&str> = t.keys().map(String::as_str).collect();
                            return Err(self.error(format!(
                                "the scene has no material `{name}`: expected one of the scene's materials ({})",
                                if known.is_empty() { "none".to_owned() } else { known.join(", ") }
                            )));
                        }
                        if next_is_index {
                            let full = show_path(&self.path[..=i]);
                            return Err(self.error(format!(
                                "the scene has no `{full}`: expected an index into an array the scene has"
                            )));
                        }
                        t.insert(name.clone(), Value::Table(Table::new()));
                    }
                    t.get_mut(name).expect("present or just inserted")
                }
                Value::Array(a) => {
                    let Some(k) = index_of(seg) else {
                        return Err(self.error(format!(
                            "`{here}` is an array: expected an index, e.g. `{here}.0`"
                        )));
                    };
                    if a.is_empty() {
                        return Err(self.error(format!(
                            "`{here}` is empty: expected a path into a value the scene has"
                        )));
                    }
                    if k >= a.len() {
                        return Err(self.error(format!(
                            "`{here}` has {} entr{}: expected an index from 0 to {}",
                            a.len(),
                            if a.len() == 1 { "y" } else { "ies" },
                            a.len() - 1
                        )));
                    }
                    if i == last {
                        a[k] = self.value.clone();
                        return Ok(());
                    }
                    &mut a[k]
                }
                other => {
                    return Err(self.error(format!(
                        "`{here}` is {}, not a table: expected a path that ends at `{here}`",
                        describe(other)
                    )));
                }
            };
        }
        Ok(())
    }
}

fn index_of(seg: &Segment) -> Option<usize> {
    match seg {
        Segment::Index(k) => Some(*k),
        Segment::Name(n) if !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) => {
            n.parse().ok()
        }
        Segment::Name(_) | Segment::Every => None,
    }
}

fn show_path(path: &[Segment]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Segment::Name(n) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(n);
            }
            Segment::Index(k) => s.push_str(&format!("[{k}]")),
            Segment::Every => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push('*');
            }
        }
    }
    s
}

fn describe(v: &Value) -> String {
    match v {
        Value::String(s) => format!("the string {s:?}"),
        Value::Integer(i) => format!("the integer {i}"),
        Value::Float(x) => format!("the number {x}"),
        Value::Boolean(b) => format!("{b}"),
        Value::Datetime(d) => format!("the date {d}"),
        Value::Array(_) => "an array".to_owned(),
        Value::Table(_) => "a table".to_owned(),
    }
}

/// Whether `c` may stand in a bare (unquoted) key: the rule of TOML's bare keys, which
/// `--set` key paths share.
#[must_use]
pub(crate) fn is_bare_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

/// `name` as one segment of a `--set` key path: bare when it can be, else in the quotes
/// a `--set` key path is read back with (`"…"`, or `'…'` for a name holding `"`).
///
/// ```
/// use illum::scene::key_segment;
/// assert_eq!(key_segment("white"), "white");
/// assert_eq!(key_segment("spot.obj#skin"), "\"spot.obj#skin\"");
/// assert_eq!(key_segment("say \"hi\""), "'say \"hi\"'");
/// ```
#[must_use]
pub fn key_segment(name: &str) -> String {
    if !name.is_empty() && name.chars().all(is_bare_key_char) {
        name.to_owned()
    } else if name.contains('"') {
        format!("'{name}'")
    } else {
        format!("\"{name}\"")
    }
}

/// `a.b[2]."quoted.key".0` → segments.
/// The most segments a `--set` key path may have (the scene format's deepest keys have four:
/// `light[0].attenuation.kc`, `material."name".color`).
pub const MAX_KEY_DEPTH: usize = 16;

fn parse_path(key: &str) -> Result<Vec<Segment>, String> {
    let bad = |why: &str| {
        format!("`{key}` is not a key path ({why}): expected dotted keys like material.white.n or light.0.position")
    };
    let mut out = Vec::new();
    let mut chars = key.chars().peekable();
    loop {
        // Refused before the path is built: applying a path nests a table per segment, and
        // 5,000 of them overflowed the stack.
        if out.len() >= MAX_KEY_DEPTH {
            return Err(too_deep(key));
        }
        // One name, bare or quoted.
        let name = match chars.peek() {
            Some(&q @ ('"' | '\'')) => {
                chars.next();
                let mut s = String::new();
                loop {
                    match chars.next() {
                        Some(c) if c == q => break,
                        Some(c) => s.push(c),
                        None => return Err(bad("an unclosed quote")),
                    }
                }
                s
            }
            Some('*') => {
                chars.next();
                out.push(Segment::Every);
                match chars.next() {
                    None => return Ok(out),
                    Some('.') => continue,
                    Some(c) => return Err(bad(&format!("unexpected `{c}` after `*`"))),
                }
            }
            _ => {
                let mut s = String::new();
                while let Some(&c) = chars.peek() {
                    if is_bare_key_char(c) {
                        s.push(c);
                        chars.next();
                    } else {
                        break;
                    }
                }
                if s.is_empty() {
                    return Err(bad("an empty name"));
                }
                s
            }
        };
        out.push(Segment::Name(name));
        // Any `[N]` after it.
        while chars.peek() == Some(&'[') {
            if out.len() >= MAX_KEY_DEPTH {
                return Err(too_deep(key));
            }
            chars.next();
            let mut digits = String::new();
            while let Some(&c) = chars.peek() {
                if c.is_ascii_digit() {
                    digits.push(c);
                    chars.next();
                } else {
                    break;
                }
            }
            if chars.next() != Some(']') || digits.is_empty() {
                return Err(bad("`[` takes an index and `]`"));
            }
            out.push(Segment::Index(
                digits.parse().map_err(|_| bad("an index too large"))?,
            ));
        }
        match chars.next() {
            None => return Ok(out),
            Some('.') => {}
            Some(c) => return Err(bad(&format!("unexpected `{c}`"))),
        }
    }
}

/// The message for a key path past [`MAX_KEY_DEPTH`].
fn too_deep(key: &str) -> String {
    format!(
        "`{}…` is more than {MAX_KEY_DEPTH} keys deep: expected a scene key such as \
         material.white.n (the deepest have 4)",
        key.chars().take(40).collect::<String>()
    )
}

/// A TOML value, or a bare word as a string.
fn parse_value(raw: &str) -> Result<Value, String> {
    match Value::deserialize(toml::de::ValueDeserializer::new(raw)) {
        Ok(v) => Ok(v),
        Err(e) => {
            let bare = raw
                .chars()
                .all(|c| c.is_alphanumeric() || "-_./+:@%,".contains(c));
            let starts_like_value = raw.starts_with(['"', '\'', '[', '{']);
            if bare && !starts_like_value {
                Ok(Value::String(raw.to_owned()))
            } else {
                let why = e.message().lines().next().unwrap_or("").trim().to_owned();
                Err(format!(
                    "`{raw}` is not a TOML value ({why}): expected a number, true or false, a string, [a, b, c] or {{ key = value }}"
                ))
            }
        }
    }
}

/// A scene with overrides applied, and the TOML text it was validated from.
#[derive(Clone, Debug)]
pub struct Overridden {
    /// The checked scene.
    pub scene: Scene,
    /// The text that was validated: the original when there are no overrides, else the
    /// overridden table written back as TOML. Equal inputs give equal texts.
    pub text: String,
}

/// Apply `overrides` in order to the scene text `text` and return the new TOML text, without
/// validating it.
///
/// # Errors
/// A TOML syntax error in `text` (located as in a file), or [`SceneError::Set`] for a path
/// that names nothing in the scene (a material it does not have, an index out of range, a key
/// under a value).
pub fn apply_overrides(
    file: &str,
    text: &str,
    overrides: &[Override],
) -> Result<String, SceneError> {
    if overrides.is_empty() {
        return Ok(text.to_owned());
    }
    let mut table: Table = match toml::from_str(text) {
        Ok(t) => t,
        // The normal path reports the syntax error with its location.
        Err(_) => {
            return Err(Scene::from_toml(file, text).err().unwrap_or_else(|| {
                SceneError::at(file, &std::sync::Arc::from(text), 0..0, "not a TOML table")
            }))
        }
    };
    for o in overrides {
        o.apply(&mut table)?;
    }
    Ok(toml::to_string(&table).expect("a TOML table always serialises"))
}

/// Parse and check the scene text `text` (named `file`, meshes relative to `base`) with
/// `overrides` applied: [`Scene::from_toml_in`] on the overridden text. What `--set` does for
/// `render`, and for any command that reads a scene.
///
/// # Errors
/// A problem in the file itself is reported at its file, line and column. Otherwise the first
/// override that makes the scene invalid is reported as [`SceneError::Set`], naming the
/// argument, with the validator's message (what was expected).
pub fn load_with_overrides(
    file: &str,
    text: &str,
    base: &Path,
    overrides: &[Override],
) -> Result<Overridden, SceneError> {
    if overrides.is_empty() {
        let scene = Scene::from_toml_in(file, text, base)?;
        return Ok(Overridden {
            scene,
            text: text.to_owned(),
        });
    }
    let new_text = apply_overrides(file, text, overrides)?;
    match Scene::from_toml_in(file, &new_text, base) {
        Ok(scene) => Ok(Overridden {
            scene,
            text: new_text,
        }),
        Err(e) => Err(blame(file, text, base, overrides, e)),
    }
}

/// Find who made the scene invalid: the file itself, else the first override after which it
/// no longer validates.
fn blame(
    file: &str,
    text: &str,
    base: &Path,
    overrides: &[Override],
    last: SceneError,
) -> SceneError {
    if let Err(e) = Scene::from_toml_in(file, text, base) {
        return e;
    }
    let Some((whole, prefixes)) = overrides.split_last() else {
        return last;
    };
    for k in 0..prefixes.len() {
        let err = match apply_overrides(file, text, &overrides[..=k]) {
            Ok(t) => Scene::from_toml_in(file, &t, base).err(),
            Err(e) => Some(e),
        };
        if let Some(e) = err {
            return attribute(&overrides[k], e);
        }
    }
    attribute(whole, last)
}

/// A validation error caused by override `o`, told as `--set KEY=VALUE: message`.
fn attribute(o: &Override, e: SceneError) -> SceneError {
    match e {
        SceneError::Invalid(inv) => {
            // Unknown keys are the key's fault; everything else the value's.
            let span = if inv.message.starts_with("unknown key") {
                o.key_span()
            } else {
                o.value_span()
            };
            // `--set KEY=VALUE` names the key already: drop the validator's `KEY`: prefix.
            let message = match inv.message.split_once("`: ") {
                Some((key, rest)) if key.starts_with('`') && !key.contains(' ') => rest.to_owned(),
                _ => inv.message,
            };
            SetError::error(&o.arg, span, message)
        }
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::{key_segment, parse_path, Segment};

    #[test]
    fn key_segment_reads_back_as_one_name() {
        for name in [
            "white",
            "spot.obj#skin",
            "a b",
            "say \"hi\"",
            "it's",
            "",
            "x-1_2",
        ] {
            let path = parse_path(&format!("material.{}.n", key_segment(name))).unwrap();
            match &path[..] {
                [Segment::Name(m), Segment::Name(got), Segment::Name(n)] => {
                    assert_eq!(
                        (m.as_str(), got.as_str(), n.as_str()),
                        ("material", name, "n")
                    );
                }
                other => panic!("{name:?} → {other:?}"),
            }
        }
    }
}
