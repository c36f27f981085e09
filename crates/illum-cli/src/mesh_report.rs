//! An OBJ or MTL error as a scene file's is shown: `file:line:col: message`, then the
//! offending line with a pointer at the token.
//!
//! [`illum::mesh::MeshError`] knows the file, line and column but not the text, and a model may be
//! gigabytes, so only the lines around the error are read back (each cut at
//! [`MAX_LINE_BYTES`]), and they are shown under their own line numbers.

use illum::mesh::MeshError;
use illum::scene::Snippet;
use miette::{Diagnostic, SourceSpan};
use std::io::{BufRead, BufReader};
use std::path::Path;

/// The most of each line kept for the pointer.
const MAX_LINE_BYTES: usize = 4096;

/// `e` as a report, with a pointer into the file when it is a parse error whose line can be
/// read back; otherwise as it displays.
pub(crate) fn mesh_report(e: MeshError) -> miette::Report {
    match &e {
        MeshError::Parse {
            file,
            line,
            column,
            message,
        } => match Excerpt::read(Path::new(file), *line) {
            Some(excerpt) => match excerpt.span(*line, *column) {
                Some(at) => miette::Report::new(Pointed {
                    headline: e.to_string(),
                    label: short_label(message),
                    source: Snippet::from_line(&excerpt.name, &excerpt.text, excerpt.first),
                    at,
                }),
                None => miette::miette!("{e}"),
            },
            None => miette::miette!("{e}"),
        },
        MeshError::Io { .. } => miette::miette!("{e}"),
    }
}

/// A mesh error with the lines around it.
#[derive(Debug, Diagnostic)]
struct Pointed {
    headline: String,
    label: String,
    #[source_code]
    source: Snippet,
    #[label("{label}")]
    at: SourceSpan,
}

impl std::fmt::Display for Pointed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.headline)
    }
}

impl std::error::Error for Pointed {}

/// Some consecutive lines of a file, the first being line `first` (1-based).
#[derive(Debug)]
struct Excerpt {
    name: String,
    first: usize,
    /// The lines, joined by `\n`.
    text: String,
}

impl Excerpt {
    /// Lines `line - 1` to `line + 1` of `path` (as the OBJ reader counts them: split at `\n`,
    /// a `\r` before it dropped, a byte-order mark at the start dropped).
    fn read(path: &Path, line: usize) -> Option<Excerpt> {
        let mut r = BufReader::with_capacity(64 * 1024, std::fs::File::open(path).ok()?);
        let first = line.saturating_sub(1).max(1);
        let mut current = 1;
        while current < first {
            let buf = r.fill_buf().ok()?;
            if buf.is_empty() {
                return None;
            }
            match buf.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    r.consume(i + 1);
                    current += 1;
                }
                None => {
                    let n = buf.len();
                    r.consume(n);
                }
            }
        }
        let mut lines = Vec::new();
        for number in first..=line + 1 {
            let mut bytes = Vec::new();
            let mut ended = false;
            loop {
                let buf = r.fill_buf().ok()?;
                if buf.is_empty() {
                    break;
                }
                let (take, newline) = match buf.iter().position(|&b| b == b'\n') {
                    Some(i) => (i, true),
                    None => (buf.len(), false),
                };
                let room = MAX_LINE_BYTES.saturating_sub(bytes.len());
                bytes.extend_from_slice(&buf[..take.min(room)]);
                r.consume(take + usize::from(newline));
                if newline {
                    ended = true;
                    break;
                }
            }
            if !ended && bytes.is_empty() && number > line {
                break; // the error is on the last line
            }
            if bytes.last() == Some(&b'\r') {
                bytes.pop();
            }
            if number == 1 && bytes.starts_with("\u{feff}".as_bytes()) {
                bytes.drain(..3);
            }
            lines.push(String::from_utf8_lossy(&bytes).into_owned());
        }
        (lines.len() > line - first).then(|| Excerpt {
            name: path.display().to_string(),
            first,
            text: lines.join("\n"),
        })
    }

    /// The token at 1-based `line` and character `column`: from there to the next blank (empty
    /// at the end of the line). `None` if the line was cut before it.
    fn span(&self, line: usize, column: usize) -> Option<SourceSpan> {
        let start_of_line: usize = self
            .text
            .split('\n')
            .take(line - self.first)
            .map(|l| l.len() + 1)
            .sum();
        let text = self.text.split('\n').nth(line - self.first)?;
        let start = match text.char_indices().nth(column.saturating_sub(1)) {
            Some((i, _)) => i,
            None if text.chars().count() + 1 == column => text.len(),
            None => return None,
        };
        let len = text[start..]
            .find(|c: char| c.is_ascii_whitespace())
            .unwrap_or(text.len() - start);
        Some((start_of_line + start, len).into())
    }
}

/// The text under the pointer, as for scene errors: what was expected, or "here".
fn short_label(message: &str) -> String {
    let first = message.lines().next().unwrap_or(message);
    match first.find("expected") {
        Some(i) if first.len() - i <= 70 => first[i..].to_owned(),
        _ => "here".to_owned(),
    }
}
