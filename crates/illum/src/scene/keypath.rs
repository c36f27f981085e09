//! The dotted key a byte of a scene file belongs to, for the errors that TOML and serde report
//! with a place but without a key (a wrong type, an array of the wrong length, an integer out
//! of i64), so that every message names its key: `` `light[1].position`: found an array of 2
//! numbers, expected 3 numbers [x, y, z] ``.

/// The key whose value contains byte `at` of `text`: the table header above it (`[image]`,
/// `[material.NAME]`, `[[light]]` counted into `light[i]`) joined with the keys before `at` on
/// its line, inline tables included (`attenuation = { d0 = … }` → `attenuation.d0`). For a
/// value spread over several lines (a multi-line array), the line where its key is. `None` when
/// `at` is not inside a value.
pub(crate) fn key_at(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let mut at = at;
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    // The line with the key: this one, or the last one above with `=` (a multi-line value).
    let mut line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let mut keys = inline_keys(&before[line_start..]);
    while keys.is_empty() && line_start > 0 {
        let end = line_start - 1;
        line_start = before[..end].rfind('\n').map_or(0, |i| i + 1);
        let line = &before[line_start..end];
        if is_header(line) {
            return None;
        }
        keys = inline_keys(line);
    }
    if keys.is_empty() {
        return None;
    }
    let table = table_at(&before[..line_start]);
    let mut path = table.unwrap_or_default();
    for k in keys {
        if !path.is_empty() {
            path.push('.');
        }
        path.push_str(&k);
    }
    Some(path)
}

fn is_header(line: &str) -> bool {
    line.trim_start().starts_with('[')
}

/// The keys assigned on `line` that are still open at its end: `a = { b = 1, c = [` → a, c.
fn inline_keys(line: &str) -> Vec<String> {
    if is_header(line) {
        return Vec::new();
    }
    // (brace depth, key) for each key still open; the open brackets and braces.
    let mut open: Vec<(usize, String)> = Vec::new();
    let mut depth = 0usize;
    let mut nest: Vec<char> = Vec::new();
    let mut token = String::new();
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '#' => break,
            '"' | '\'' => {
                // A quoted key or a string value: read to the closing quote.
                let mut s = String::new();
                while let Some(d) = chars.next() {
                    if d == '\\' && c == '"' {
                        if let Some(e) = chars.next() {
                            s.push(e);
                        }
                    } else if d == c {
                        break;
                    } else {
                        s.push(d);
                    }
                }
                token = s;
            }
            '=' => {
                let key = token.trim().to_owned();
                open.retain(|(d, _)| *d < depth);
                if !key.is_empty() {
                    open.push((depth, key));
                }
                token.clear();
            }
            '[' => {
                nest.push('[');
                token.clear();
            }
            ']' => {
                nest.pop();
                token.clear();
            }
            '{' => {
                nest.push('{');
                depth += 1;
                token.clear();
            }
            '}' => {
                nest.pop();
                depth = depth.saturating_sub(1);
                open.retain(|(d, _)| *d < depth);
                token.clear();
            }
            ',' if nest.last() == Some(&'{') => {
                // The next key of the inline table replaces the last one at this depth.
                open.retain(|(d, _)| *d < depth);
                token.clear();
            }
            _ => token.push(c),
        }
    }
    open.into_iter().map(|(_, k)| k).collect()
}

/// The table of the lines in `text` (everything above the key's line): the last header, with
/// `[[NAME]]` numbered by how many came before.
fn table_at(text: &str) -> Option<String> {
    let mut table = None;
    let mut counts: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    for line in text.lines() {
        let l = line.split('#').next().unwrap_or("").trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|h| h.strip_suffix("]]")) {
            let name = name.trim().replace(['"', '\''], "");
            let n = counts.entry(name.clone()).or_insert(0);
            table = Some(format!("{name}[{n}]"));
            *n += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            table = Some(name.trim().replace(['"', '\''], ""));
        }
    }
    table
}

/// TOML's and serde's message for a value, with the key in front and in this format's words:
/// `` `image.width`: wrong type: found string "big", expected an integer ``. Messages that
/// already name a key (unknown and duplicate keys) or are about the syntax are kept as they are.
pub(crate) fn with_key(text: &str, span: &std::ops::Range<usize>, message: String) -> String {
    let about_a_value = [
        "wrong type",
        "invalid length",
        "invalid value",
        "number too",
    ]
    .iter()
    .any(|p| message.starts_with(p));
    if !about_a_value {
        return message;
    }
    let message = reword(&message);
    match key_at(text, span.start) {
        Some(key) => format!("`{key}`: {message}"),
        None => message,
    }
}

/// serde's wordings of a few value errors, as a user would say them.
fn reword(message: &str) -> String {
    if let Some(rest) = message.strip_prefix("invalid length ") {
        // "invalid length 2, expected an array of length 3" (arrays of f32)
        if let Some((n, expected)) = rest.split_once(", expected ") {
            let expected = match expected {
                "an array of length 3" => "3 numbers [x, y, z]",
                other => other,
            };
            let found = match n {
                "0" => "an empty array".to_owned(),
                "1" => "an array of 1 value".to_owned(),
                n => format!("an array of {n} values"),
            };
            return format!("found {found}, expected {expected}");
        }
    }
    if message.starts_with("number too large to fit in target type") {
        return "found a number beyond the 64-bit integer range, expected an integer".to_owned();
    }
    if message.starts_with("number too small to fit in target type") {
        return "found a number beyond the 64-bit integer range, expected an integer".to_owned();
    }
    message.to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(text: &str, needle: &str) -> Option<String> {
        key_at(text, text.find(needle).unwrap())
    }

    #[test]
    fn names_keys_in_tables_arrays_of_tables_and_inline_tables() {
        let t = "[image]\nwidth = \"big\"\n[[light]]\nkind = \"point\"\n[[light]]\n\
                 position = [1, 2]\nattenuation = { kc = 1, kq = \"x\" }\n\
                 [material.\"m\"]\nkd = [1,\n  2]\n[[object]]\nkind = 3\n";
        assert_eq!(key(t, "\"big\"").as_deref(), Some("image.width"));
        assert_eq!(key(t, "[1, 2]").as_deref(), Some("light[1].position"));
        assert_eq!(key(t, "\"x\"").as_deref(), Some("light[1].attenuation.kq"));
        assert_eq!(key(t, "  2]").as_deref(), Some("material.m.kd"));
        assert_eq!(key(t, "3\n").as_deref(), Some("object[0].kind"));
        assert_eq!(key("width = 3\n", "3").as_deref(), Some("width"));
        assert_eq!(
            key("t = { a = [1, \"x\"] }\n", "\"x").as_deref(),
            Some("t.a")
        );
        assert_eq!(key("[image]\n", "image"), None);
    }

    #[test]
    fn rewords_serde_messages() {
        let t = "[light]\nposition = [1, 2]\n";
        let span = 19..25;
        assert_eq!(
            with_key(
                t,
                &span,
                "invalid length 2, expected an array of length 3".into()
            ),
            "`light.position`: found an array of 2 values, expected 3 numbers [x, y, z]"
        );
        assert_eq!(
            with_key(t, &span, "unknown key `x`".into()),
            "unknown key `x`"
        );
    }
}
