//! A tokenizer for the BVH hierarchy, tracking lines and columns, and number parsing with the
//! value limits. Tokens borrow the source; nothing here allocates except an error message.

use super::BvhErrorKind;
use crate::limits::MAX_ABS_VALUE;

/// A parse failure before the path is attached: 1-based line and column.
#[derive(Debug)]
pub(super) struct Fail {
    pub line: usize,
    pub column: usize,
    pub kind: BvhErrorKind,
}

/// A word or a brace, with where it starts.
#[derive(Clone, Copy, Debug)]
pub(super) struct Token<'a> {
    pub text: &'a str,
    /// Byte offset of the token in the source.
    pub start: usize,
    /// 1-based line.
    pub line: usize,
    /// Byte offset of the start of that line.
    pub line_start: usize,
}

impl Token<'_> {
    /// An error located at this token.
    pub fn fail(&self, src: &str, kind: BvhErrorKind) -> Fail {
        Fail { line: self.line, column: column(src, self.line_start, self.start), kind }
    }

    /// Case-insensitive keyword comparison: exporters disagree on `End Site` / `End site`.
    pub fn is(&self, keyword: &str) -> bool {
        self.text.eq_ignore_ascii_case(keyword)
    }

    /// Byte offset just past the token.
    pub fn end(&self) -> usize {
        self.start + self.text.len()
    }
}

/// 1-based column (in characters) of byte `at` on the line that starts at `line_start`.
pub(super) fn column(src: &str, line_start: usize, at: usize) -> usize {
    src.get(line_start..at).map_or(1, |s| s.chars().count() + 1)
}

pub(super) use crate::io::shown;

/// The lexer state; `Copy` so that a caller can look ahead and step back.
#[derive(Clone, Copy, Debug)]
pub(super) struct Lexer<'a> {
    src: &'a str,
    pos: usize,
    line: usize,
    line_start: usize,
}

impl<'a> Lexer<'a> {
    pub fn new(src: &'a str) -> Self {
        // A UTF-8 byte order mark is not part of the first word.
        let pos = if src.starts_with('\u{feff}') { 3 } else { 0 };
        Self { src, pos, line: 1, line_start: pos }
    }

    pub fn src(&self) -> &'a str {
        self.src
    }

    /// Byte offset of the next unread byte.
    pub fn pos(&self) -> usize {
        self.pos
    }

    /// 1-based line of the next unread byte.
    pub fn line(&self) -> usize {
        self.line
    }

    /// An error at the current position (used at the end of the file).
    pub fn fail_here(&self, kind: BvhErrorKind) -> Fail {
        Fail { line: self.line, column: column(self.src, self.line_start, self.pos), kind }
    }

    fn skip_space(&mut self, newlines: bool) {
        let bytes = self.src.as_bytes();
        while let Some(&b) = bytes.get(self.pos) {
            match b {
                b'\n' if newlines => {
                    self.pos += 1;
                    self.line += 1;
                    self.line_start = self.pos;
                }
                b'\n' => return,
                b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c' => self.pos += 1,
                _ => return,
            }
        }
    }

    fn word(&mut self) -> Option<Token<'a>> {
        let bytes = self.src.as_bytes();
        let start = self.pos;
        let first = *bytes.get(start)?;
        if first == b'\n' {
            return None;
        }
        if first == b'{' || first == b'}' {
            self.pos += 1;
        } else {
            // Braces end a word so that `Hips{` reads as `Hips` `{`. Splitting at ASCII bytes
            // only keeps every slice on a char boundary.
            while let Some(&b) = bytes.get(self.pos) {
                if b.is_ascii_whitespace() || b == b'\x0b' || b == b'{' || b == b'}' {
                    break;
                }
                self.pos += 1;
            }
        }
        let text = self.src.get(start..self.pos)?;
        Some(Token { text, start, line: self.line, line_start: self.line_start })
    }

    /// The next token, across line breaks; `None` at the end of the file.
    pub fn next(&mut self) -> Option<Token<'a>> {
        self.skip_space(true);
        self.word()
    }

    /// The next token on the current line; `None` at a line break or the end of the file.
    pub fn next_on_line(&mut self) -> Option<Token<'a>> {
        self.skip_space(false);
        self.word()
    }

    /// The next token, or an end-of-file error saying what was expected.
    pub fn expect_any(&mut self, expected: &'static str) -> Result<Token<'a>, Fail> {
        match self.next() {
            Some(t) => Ok(t),
            None => Err(self.fail_here(BvhErrorKind::UnexpectedEof { expected })),
        }
    }

    /// The next token, which must be `keyword` (case-insensitive).
    pub fn expect(&mut self, keyword: &'static str) -> Result<Token<'a>, Fail> {
        let t = self.expect_any(keyword)?;
        if t.is(keyword) { Ok(t) } else { Err(unexpected(self.src, &t, keyword)) }
    }

    /// The next token parsed as a number within the value limits.
    pub fn number(&mut self, expected: &'static str) -> Result<f64, Fail> {
        let t = self.expect_any(expected)?;
        number(t.text).map_err(|kind| t.fail(self.src, kind))
    }
}

/// An "expected …, found …" error at `t`.
pub(super) fn unexpected(src: &str, t: &Token<'_>, expected: &'static str) -> Fail {
    t.fail(src, BvhErrorKind::UnexpectedToken { expected, found: shown(t.text) })
}

/// Parses one number and applies [`MAX_ABS_VALUE`].
#[inline]
pub(super) fn number(text: &str) -> Result<f64, BvhErrorKind> {
    let Ok(value) = text.parse::<f64>() else {
        return Err(BvhErrorKind::BadNumber { text: shown(text) });
    };
    if value.abs() <= MAX_ABS_VALUE {
        return Ok(value);
    }
    // `1e400` overflows to infinity: that is an absurd magnitude, not a NaN/inf literal.
    let literal = text.bytes().any(|b| matches!(b, b'n' | b'N' | b'i' | b'I'));
    if value.is_nan() || (value.is_infinite() && literal) {
        Err(BvhErrorKind::NonFinite { text: shown(text) })
    } else {
        Err(BvhErrorKind::OutOfRange { value })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;

    #[test]
    fn tokens_lines_and_columns() {
        let src = "\u{feff}ROOT Hips{\n\t OFFSET 1 -2.5 .3\r\n}";
        let mut lx = Lexer::new(src);
        let t = lx.next().unwrap();
        assert_eq!((t.text, t.line, column(src, t.line_start, t.start)), ("ROOT", 1, 1));
        assert_eq!(lx.next_on_line().unwrap().text, "Hips");
        assert_eq!(lx.next_on_line().unwrap().text, "{");
        assert!(lx.next_on_line().is_none());
        let t = lx.next().unwrap();
        assert_eq!((t.text, t.line, column(src, t.line_start, t.start)), ("OFFSET", 2, 3));
        assert_eq!(lx.number("x").unwrap(), 1.0);
        assert_eq!(lx.number("y").unwrap(), -2.5);
        assert_eq!(lx.number("z").unwrap(), 0.3);
        assert_eq!(lx.next().unwrap().line, 3);
        assert!(lx.next().is_none());
    }

    #[test]
    fn number_limits() {
        assert!(matches!(number("NaN"), Err(BvhErrorKind::NonFinite { .. })));
        assert!(matches!(number("-inf"), Err(BvhErrorKind::NonFinite { .. })));
        assert!(matches!(number("1e40"), Err(BvhErrorKind::OutOfRange { .. })));
        assert!(matches!(number("1e400"), Err(BvhErrorKind::OutOfRange { .. })));
        assert!(matches!(number("1.2.3"), Err(BvhErrorKind::BadNumber { .. })));
        assert_eq!(number("-1e7").unwrap(), -1e7);
        assert_eq!(shown(&"é".repeat(100)).chars().count(), 41);
    }
}
