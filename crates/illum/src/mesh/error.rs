//! The error type of the OBJ and MTL readers, and the line reader they share, which knows the
//! file, line and column of every token so that every error can say where it is.

use std::path::PathBuf;

/// An error reading an OBJ or MTL file.
///
/// Both variants display as `file:...`, so a message always starts with the file it is about:
/// `model.obj: cannot read: No such file or directory (os error 2)` or
/// `model.obj:12:3: ...`.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read at all.
    #[error("{}: cannot read: {cause}", path.display())]
    Io {
        /// The file that could not be read.
        path: PathBuf,
        /// Why it could not be read.
        cause: std::io::Error,
    },
    /// The file was read but its text is not valid OBJ or MTL.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file's name as given to the parser (for [`load_obj`](super::obj::load_obj), the
        /// path of the OBJ or MTL file).
        file: String,
        /// 1-based line number.
        line: usize,
        /// 1-based column, counted in characters (not bytes).
        column: usize,
        /// What was found and what was expected.
        message: String,
    },
}

/// At most this many warnings are kept; the rest are counted in a last summary warning, so
/// that a huge file full of unknown statements cannot make the warning list the bottleneck.
const MAX_WARNINGS: usize = 1000;

/// Collects warnings, keeping the first [`MAX_WARNINGS`].
#[derive(Debug, Default)]
pub(crate) struct Warnings {
    list: Vec<String>,
    dropped: usize,
}

impl Warnings {
    /// Adds a warning; `make` is only called while there is room.
    pub(crate) fn push(&mut self, make: impl FnOnce() -> String) {
        if self.list.len() < MAX_WARNINGS {
            self.list.push(make());
        } else {
            self.dropped += 1;
        }
    }

    /// Whether no warning was pushed.
    pub(crate) fn is_empty(&self) -> bool {
        self.list.is_empty() && self.dropped == 0
    }

    /// Adds warnings collected elsewhere (an MTL file's, say).
    pub(crate) fn extend(&mut self, other: Vec<String>) {
        for w in other {
            self.push(|| w);
        }
    }

    /// The warnings, with a last line counting those that were left out.
    pub(crate) fn finish(mut self) -> Vec<String> {
        if self.dropped > 0 {
            self.list.push(format!(
                "{} more warnings not shown (only the first {MAX_WARNINGS} are kept)",
                self.dropped
            ));
        }
        self.list
    }
}

/// Where a physical line starts inside a logical (continued) line.
#[derive(Debug, Clone, Copy)]
struct Segment {
    /// Byte offset in the logical line.
    start: usize,
    /// 1-based physical line number.
    line: usize,
}

/// Splits a file into logical lines: a UTF-8 BOM is dropped, `\n` and `\r\n` end lines, a `#`
/// at the start of a line or after whitespace starts a comment that runs to the end of the
/// line, blank and comment-only lines are skipped, and a line whose last non-blank character is
/// a backslash continues on the next line (the backslash and the line break read as a space).
/// A comment line never continues. (A `#` inside a token, as in `1.#IND`, is part of the token,
/// so that such a value is reported as a bad number instead of being silently cut short.)
pub(crate) struct Source<'a> {
    file: &'a str,
    rest: &'a str,
    next_line: usize,
    buf: String,
    segments: Vec<Segment>,
}

impl<'a> Source<'a> {
    /// A reader of `text`, whose errors name `file`.
    pub(crate) fn new(file: &'a str, text: &'a str) -> Self {
        Source {
            file,
            rest: text.strip_prefix('\u{feff}').unwrap_or(text),
            next_line: 1,
            buf: String::new(),
            segments: Vec::with_capacity(1),
        }
    }

    /// A reader of `text`, a part of a file that starts at physical line `first_line` with a
    /// whole logical line (no byte order mark is dropped: only a file's first byte may be one).
    pub(crate) fn starting_at(file: &'a str, text: &'a str, first_line: usize) -> Self {
        Source {
            file,
            rest: text,
            next_line: first_line,
            buf: String::new(),
            segments: Vec::with_capacity(1),
        }
    }

    /// Where the next line starts: its byte offset in the text given to the reader (`text`
    /// of [`Source::starting_at`]) and its physical line number.
    pub(crate) fn position(&self, text: &str) -> (usize, usize) {
        (text.len() - self.rest.len(), self.next_line)
    }

    /// The next physical line without its line break and comment, and its number.
    ///
    /// One pass over the bytes finds both the line break and the comment: lines are short, so
    /// this beats two `memchr` calls.
    fn physical(&mut self) -> Option<(&'a str, usize)> {
        if self.rest.is_empty() {
            return None;
        }
        let bytes = self.rest.as_bytes();
        let mut comment = None;
        let mut end = bytes.len();
        let mut previous_is_space = true;
        for (i, &b) in bytes.iter().enumerate() {
            if b == b'\n' {
                end = i;
                break;
            }
            if b == b'#' && previous_is_space && comment.is_none() {
                comment = Some(i);
            }
            previous_is_space = is_space(b);
        }
        let line = &self.rest[..end];
        self.rest = self.rest.get(end + 1..).unwrap_or("");
        let number = self.next_line;
        self.next_line += 1;
        let line = match comment {
            Some(i) => &line[..i],
            None => line.strip_suffix('\r').unwrap_or(line),
        };
        Some((line, number))
    }

    /// Lets `read` take the next physical line straight from the text: `read` gets the rest
    /// of the text and gives the length of the first line it read, break included. It must
    /// take only a line that is the whole logical line [`Source::next_line`] would return (no
    /// comment, no continuation, not blank, ended by a break; the OBJ reader's
    /// `Parser::plain`), and the reader then moves past it. `false` (`read` gave `None`)
    /// leaves the reader as it was.
    pub(crate) fn plain(&mut self, read: impl FnOnce(&'a str) -> Option<usize>) -> bool {
        let Some(len) = read(self.rest) else {
            return false;
        };
        debug_assert_eq!(self.rest.as_bytes()[len - 1], b'\n', "a line and its break");
        self.rest = &self.rest[len..];
        self.next_line += 1;
        true
    }

    /// The next logical line that is not blank, or `None` at the end of the file.
    pub(crate) fn next_line(&mut self) -> Option<Line<'_>> {
        loop {
            let (content, number) = self.physical()?;
            if is_blank(content) {
                continue;
            }
            self.segments.clear();
            self.segments.push(Segment {
                start: 0,
                line: number,
            });
            let Some(head) = continued(content) else {
                return Some(Line {
                    text: content,
                    segments: &self.segments,
                    file: self.file,
                });
            };
            self.buf.clear();
            self.buf.push_str(head);
            self.buf.push(' ');
            while let Some((content, number)) = self.physical() {
                self.segments.push(Segment {
                    start: self.buf.len(),
                    line: number,
                });
                match continued(content) {
                    Some(head) => {
                        self.buf.push_str(head);
                        self.buf.push(' ');
                    }
                    None => {
                        self.buf.push_str(content);
                        break;
                    }
                }
            }
            return Some(Line {
                text: &self.buf,
                segments: &self.segments,
                file: self.file,
            });
        }
    }
}

/// Whitespace between tokens: space, tab, and the other ASCII blanks (a stray `\r` included).
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c')
}

fn is_blank(s: &str) -> bool {
    s.bytes().all(is_space)
}

/// The line without its trailing backslash, if it ends with one.
fn continued(s: &str) -> Option<&str> {
    let trimmed = s.trim_end_matches(is_space_char);
    trimmed.strip_suffix('\\')
}

/// One logical line of a [`Source`].
pub(crate) struct Line<'s> {
    /// The line's text, without comment and line break (continuations joined).
    pub(crate) text: &'s str,
    segments: &'s [Segment],
    file: &'s str,
}

/// A whitespace-separated token and its byte offset in its [`Line`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct Token<'s> {
    /// Byte offset in the line.
    pub(crate) off: usize,
    /// The token's text.
    pub(crate) s: &'s str,
}

impl Token<'_> {
    /// The offset just past the token.
    pub(crate) fn end(&self) -> usize {
        self.off + self.s.len()
    }
}

impl<'s> Line<'s> {
    /// The (first) physical line number.
    pub(crate) fn number(&self) -> usize {
        self.segments[0].line
    }

    /// The file name.
    pub(crate) fn file(&self) -> &'s str {
        self.file
    }

    /// Physical line and character column (both 1-based) of byte offset `off`.
    fn position(&self, off: usize) -> (usize, usize) {
        let off = off.min(self.text.len());
        let i = self.segments.partition_point(|s| s.start <= off).max(1) - 1;
        let seg = self.segments[i];
        let column = self
            .text
            .get(seg.start..off)
            .map_or(0, |s| s.chars().count())
            + 1;
        (seg.line, column)
    }

    /// A parse error at byte offset `off` of this line.
    pub(crate) fn error(&self, off: usize, message: impl Into<String>) -> MeshError {
        let (line, column) = self.position(off);
        MeshError::Parse {
            file: self.file.to_owned(),
            line,
            column,
            message: message.into(),
        }
    }

    /// A warning about this line: `file:line: message`.
    pub(crate) fn warning(&self, message: &str) -> String {
        format!("{}:{}: {message}", self.file, self.number())
    }

    /// The tokens of the line.
    pub(crate) fn tokens(&self) -> Tokens<'s> {
        Tokens {
            text: self.text,
            pos: 0,
        }
    }

    /// The text after `tok`, trimmed, with its offset (the end of the line when it is empty).
    pub(crate) fn rest_after(&self, tok: Token<'_>) -> Token<'s> {
        let after = &self.text[tok.end()..];
        let lead = after.len() - after.trim_start_matches(is_space_char).len();
        let s = after[lead..].trim_end_matches(is_space_char);
        Token {
            off: tok.end() + lead,
            s,
        }
    }
}

fn is_space_char(c: char) -> bool {
    c.is_ascii() && is_space(c as u8)
}

/// Iterator over the tokens of a [`Line`].
pub(crate) struct Tokens<'s> {
    text: &'s str,
    pos: usize,
}

impl<'s> Iterator for Tokens<'s> {
    type Item = Token<'s>;

    fn next(&mut self) -> Option<Token<'s>> {
        let bytes = self.text.as_bytes();
        let mut i = self.pos;
        while i < bytes.len() && is_space(bytes[i]) {
            i += 1;
        }
        if i == bytes.len() {
            self.pos = i;
            return None;
        }
        let start = i;
        while i < bytes.len() && !is_space(bytes[i]) {
            i += 1;
        }
        self.pos = i;
        Some(Token {
            off: start,
            s: &self.text[start..i],
        })
    }
}

/// `s` as shown inside a message: at most 40 characters, control characters escaped.
pub(crate) fn shown(s: &str) -> String {
    const MAX: usize = 40;
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == MAX {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Parses a finite `f32`: `.5`, `1.`, `+1`, `1e-5`, `1E+03`, `-0`, exponents with leading
/// zeros; values too small for `f32` round to zero (or a subnormal). NaN, infinities and values
/// that overflow `f32` (such as `1e39`) are errors. `statement` names the statement in the
/// message.
pub(crate) fn parse_f32(
    line: &Line<'_>,
    tok: Token<'_>,
    statement: &str,
) -> Result<f32, MeshError> {
    match tok.s.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => {
            let lower = tok.s.trim_start_matches(['+', '-']).to_ascii_lowercase();
            let message = if lower.starts_with("nan") || lower.starts_with("inf") {
                format!(
                    "`{statement}`: `{}` is not a finite number (NaN and infinity are not allowed)",
                    shown(tok.s)
                )
            } else {
                format!(
                    "`{statement}`: `{}` is too large for a 32-bit float (the largest is about \
                     3.4e38)",
                    shown(tok.s)
                )
            };
            Err(line.error(tok.off, message))
        }
        Err(_) => Err(line.error(
            tok.off,
            format!("`{statement}`: expected a number, found `{}`", shown(tok.s)),
        )),
    }
}
