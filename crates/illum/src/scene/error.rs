//! Errors in scene input, each pointing at the file, line and column it is about.

use miette::{Diagnostic, MietteError, MietteSpanContents, SourceCode, SourceSpan, SpanContents};
use std::ops::Range;
use std::path::PathBuf;
use std::sync::Arc;

/// Where in a text a problem is: file name, 1-based line and column, and the byte range.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file's name as the user gave it.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
    /// The byte range in the file.
    pub span: Range<usize>,
}

impl Location {
    /// The location of byte range `span` in `text`.
    #[must_use]
    pub fn in_text(file: &str, text: &str, span: Range<usize>) -> Location {
        let start = span.start.min(text.len());
        let before = &text[..floor_char_boundary(text, start)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Location {
            file: file.to_owned(),
            line,
            column,
            span,
        }
    }
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl std::fmt::Display for Location {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// Why a scene could not be read.
#[derive(Debug, thiserror::Error, Diagnostic)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{}: cannot read: {cause}", path.display())]
    Io {
        /// The path as given.
        path: PathBuf,
        /// What the operating system said.
        cause: std::io::Error,
    },
    /// The file was read but is not a valid scene: bad syntax, an unknown key, a wrong type or
    /// an out-of-range value.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Invalid(Box<Invalid>),
    /// A `--set KEY=VALUE` override that cannot be used, or that makes the scene invalid.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Set(Box<super::overrides::SetError>),
}

/// A problem at a place in a text: what `file:line:col: message` says, with the text for a
/// pointer into it.
#[derive(Debug, thiserror::Error, Diagnostic)]
#[error("{location}: {message}")]
pub struct Invalid {
    /// Where.
    pub location: Location,
    /// What is wrong and what was expected.
    pub message: String,
    /// The text, for the pointer into it (a window of it when the line is very long).
    #[source_code]
    pub source_code: Snippet,
    /// The byte range pointed at, in `source_code` (in the text itself: `location.span`).
    #[label("{label}")]
    pub at: SourceSpan,
    /// A short text under the pointer.
    pub label: String,
}

impl SceneError {
    /// An error about the byte range `span` of `text`, read from `file`.
    #[must_use]
    pub fn at(
        file: &str,
        text: &Arc<str>,
        span: Range<usize>,
        message: impl Into<String>,
    ) -> SceneError {
        let message = message.into();
        let span = clamp_span(span, text.len());
        let label = short_label(&message);
        let (source_code, at) = Snippet::around(file, text, span.clone());
        SceneError::Invalid(Box::new(Invalid {
            location: Location::in_text(file, text, span),
            message,
            source_code,
            at,
            label,
        }))
    }

    /// The location, for errors that have one.
    #[must_use]
    pub fn location(&self) -> Option<&Location> {
        match self {
            SceneError::Invalid(e) => Some(&e.location),
            SceneError::Io { .. } | SceneError::Set(_) => None,
        }
    }
}

/// The longest line drawn whole under a message, in bytes; of a longer one, a window of about
/// this size around the place pointed at. (miette cannot draw a pointer past column 65,535: it
/// panicked on a long line.)
pub const MAX_SHOWN_LINE: usize = 1024;

/// The text a pointer is drawn into: the whole text, or a window of the line pointed at when
/// that line is longer than [`MAX_SHOWN_LINE`], drawn under its own line number.
#[derive(Clone, Debug)]
pub struct Snippet {
    name: String,
    text: Arc<str>,
    /// The line number of `text`'s first line, less one.
    lines_before: usize,
}

impl Snippet {
    /// `text`, some consecutive lines of the file `name` whose first is line `first_line`
    /// (1-based), drawn under their own line numbers (an OBJ error's lines read back).
    #[must_use]
    pub fn from_line(name: &str, text: &str, first_line: usize) -> Snippet {
        Snippet {
            name: name.to_owned(),
            text: Arc::from(text),
            lines_before: first_line.saturating_sub(1),
        }
    }

    /// The snippet of `text` (named `name`) for pointing at `span`, and the span in it.
    #[must_use]
    pub fn around(name: &str, text: &Arc<str>, span: Range<usize>) -> (Snippet, SourceSpan) {
        let span = clamp_span(span, text.len());
        let line_start = text[..floor_char_boundary(text, span.start)]
            .rfind('\n')
            .map_or(0, |i| i + 1);
        let line_end = text[span.start..]
            .find('\n')
            .map_or(text.len(), |i| span.start + i);
        if line_end - line_start <= MAX_SHOWN_LINE {
            let snippet = Snippet {
                name: name.to_owned(),
                text: Arc::clone(text),
                lines_before: 0,
            };
            return (snippet, (span.start, span.end - span.start).into());
        }
        let from = floor_char_boundary(
            text,
            span.start
                .saturating_sub(MAX_SHOWN_LINE / 4)
                .max(line_start),
        );
        let to = ceil_char_boundary(text, (from + MAX_SHOWN_LINE).min(line_end));
        let start = span.start - from;
        let end = span.end.min(to).max(span.start) - from;
        let snippet = Snippet {
            name: name.to_owned(),
            text: Arc::from(&text[from..to]),
            lines_before: text[..line_start].matches('\n').count(),
        };
        (snippet, (start, end - start).into())
    }
}

impl SourceCode for Snippet {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let inner = self.text.read_span(span, before, after)?;
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            *inner.span(),
            inner.line() + self.lines_before,
            inner.column(),
            inner.line_count(),
        )))
    }
}

fn ceil_char_boundary(text: &str, mut i: usize) -> usize {
    while i < text.len() && !text.is_char_boundary(i) {
        i += 1;
    }
    i
}

fn clamp_span(span: Range<usize>, len: usize) -> Range<usize> {
    let start = span.start.min(len);
    let end = span.end.clamp(start, len);
    start..end
}

/// The text under the pointer: what was expected, which the headline above already explains in
/// full; "here" when the message has no such part.
fn short_label(message: &str) -> String {
    let first = message.lines().next().unwrap_or(message);
    match first.find("expected") {
        Some(i) if first.len() - i <= 70 => first[i..].to_owned(),
        _ => "here".to_owned(),
    }
}
