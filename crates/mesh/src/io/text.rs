//! Line and token helpers shared by the text readers (OFF, OBJ, ascii PLY, ascii STL).

use crate::error::{ParseError, ParseErrorKind, Position, snippet};

/// Iterates over the lines of a byte buffer with 1-based line numbers.
///
/// Accepts `\n`, `\r\n` and lone `\r` (classic Mac OS) endings, and skips a
/// UTF-8 byte order mark at the start. A line that is not UTF-8 is an error
/// naming it, so binary garbage fed to a text reader fails at its first line.
#[derive(Debug, Clone)]
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    line: usize,
    format: &'static str,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(bytes: &'a [u8], format: &'static str) -> Self {
        Lines {
            rest: strip_bom(bytes),
            line: 0,
            format,
        }
    }

    /// Number of the line returned last (0 before the first).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// Bytes not yet consumed.
    pub(crate) fn remaining(&self) -> &'a [u8] {
        self.rest
    }

    /// Byte offset of the unconsumed rest within the original buffer, given its length.
    pub(crate) fn offset_in(&self, total_len: usize) -> usize {
        total_len - self.rest.len()
    }

    /// The next line, without its line ending.
    pub(crate) fn next_line(&mut self) -> Option<Result<&'a str, ParseError>> {
        if self.rest.is_empty() {
            return None;
        }
        let end = self
            .rest
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .unwrap_or(self.rest.len());
        let raw = &self.rest[..end];
        // `\r\n` is one line break; a lone `\r` or `\n` is one too.
        let next = match self.rest.get(end..) {
            Some([b'\r', b'\n', ..]) => end + 2,
            Some([_, ..]) => end + 1,
            _ => end,
        };
        self.rest = &self.rest[next..];
        self.line += 1;
        Some(std::str::from_utf8(raw).map_err(|_| {
            ParseError::new(
                self.format,
                Position::Line(self.line),
                ParseErrorKind::BadToken {
                    expected: "text".into(),
                    found: "non-UTF-8 bytes".into(),
                },
            )
        }))
    }

    /// The next line that holds something besides white space and a comment
    /// starting with `comment`; returns the line with the comment removed and
    /// trimmed.
    pub(crate) fn next_content(&mut self, comment: char) -> Option<Result<&'a str, ParseError>> {
        loop {
            match self.next_line()? {
                Err(e) => return Some(Err(e)),
                Ok(l) => {
                    let l = match l.find(comment) {
                        Some(i) => &l[..i],
                        None => l,
                    }
                    .trim();
                    if !l.is_empty() {
                        return Some(Ok(l));
                    }
                }
            }
        }
    }

    /// An error at the current line.
    pub(crate) fn error(&self, kind: ParseErrorKind) -> ParseError {
        ParseError::new(self.format, Position::Line(self.line.max(1)), kind)
    }

    /// A "bad token" error at the current line.
    pub(crate) fn bad_token(&self, expected: &str, found: &str) -> ParseError {
        self.error(ParseErrorKind::BadToken {
            expected: expected.to_string(),
            found: snippet(found),
        })
    }

    /// A "truncated" error at the current line.
    pub(crate) fn truncated(&self, expected: impl Into<String>) -> ParseError {
        self.error(ParseErrorKind::Truncated {
            expected: expected.into(),
        })
    }

    /// Parses a token as a finite coordinate of vertex `vertex`.
    pub(crate) fn coord(&self, token: Option<&str>, vertex: usize) -> Result<f64, ParseError> {
        let token =
            token.ok_or_else(|| self.truncated(format!("3 coordinates of vertex {vertex}")))?;
        let x: f64 = token
            .parse()
            .map_err(|_| self.bad_token("a number", token))?;
        if !x.is_finite() {
            return Err(self.error(ParseErrorKind::NonFinite { vertex }));
        }
        Ok(x)
    }

    /// Parses a token as an integer.
    pub(crate) fn int<T: std::str::FromStr>(
        &self,
        token: Option<&str>,
        what: &str,
    ) -> Result<T, ParseError> {
        let token = token.ok_or_else(|| self.truncated(what.to_string()))?;
        token.parse().map_err(|_| self.bad_token(what, token))
    }
}

/// The UTF-8 byte order mark some editors write at the start of a text file.
pub(crate) const BOM: &[u8] = b"\xEF\xBB\xBF";

/// The input without a leading UTF-8 byte order mark.
pub(crate) fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(BOM).unwrap_or(bytes)
}

/// Formats an `f64` so that parsing it back gives the same bits (Rust's
/// shortest round-trip representation).
pub(crate) fn push_f64(out: &mut String, x: f64) {
    use std::fmt::Write;
    // Writing to a String cannot fail.
    let _ = write!(out, "{x:?}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_comments() {
        let mut l = Lines::new(b"a\r\n  # c\n\nb # x\nc", "T");
        assert_eq!(l.next_content('#').unwrap().unwrap(), "a");
        assert_eq!(l.line(), 1);
        assert_eq!(l.next_content('#').unwrap().unwrap(), "b");
        assert_eq!(l.line(), 4);
        assert_eq!(l.next_content('#').unwrap().unwrap(), "c");
        assert!(l.next_content('#').is_none());
    }

    #[test]
    fn bom_and_classic_mac_line_endings() {
        // Issue #15: a byte order mark is skipped, a lone `\r` ends a line.
        let mut l = Lines::new(b"\xEF\xBB\xBFa\rb\r\rc\r\nd\n\re", "T");
        let got: Vec<_> = std::iter::from_fn(|| l.next_content('#'))
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(got, ["a", "b", "c", "d", "e"]);
        assert_eq!(l.line(), 7);
        let mut l = Lines::new(b"\xEF\xBB\xBFx\r", "T");
        assert_eq!(l.next_line().unwrap().unwrap(), "x");
        assert!(l.next_line().is_none());
        assert_eq!(l.offset_in(5), 5);
    }

    #[test]
    fn tokens() {
        let l = Lines::new(b"", "T");
        assert_eq!(l.coord(Some("1e-3"), 0).unwrap(), 1e-3);
        assert!(l.coord(Some("nan"), 0).is_err());
        assert!(l.coord(Some("x"), 0).is_err());
        assert!(l.coord(None, 0).is_err());
        assert_eq!(l.int::<u32>(Some("7"), "count").unwrap(), 7);
        assert!(l.int::<u32>(Some("-7"), "count").is_err());
        let mut s = String::new();
        push_f64(&mut s, 0.1 + 0.2);
        assert_eq!(s.parse::<f64>().unwrap(), 0.1 + 0.2);
        assert!(Lines::new(b"\xff\xfe", "T").next_line().unwrap().is_err());
    }
}
