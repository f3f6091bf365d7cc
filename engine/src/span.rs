//! Source positions and the error type for text the user wrote (formulas, models, files).

use std::fmt;

use thiserror::Error;

/// A byte range into a source text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// The span `start..end`.
    pub fn new(start: usize, end: usize) -> Self {
        Self { start, end }
    }

    /// The smallest span covering both.
    #[must_use]
    pub fn join(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }

    /// The text this span covers (empty if out of range).
    pub fn text(self, source: &str) -> &str {
        source.get(self.start..self.end).unwrap_or("")
    }
}

/// A 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct LineCol {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in characters.
    pub col: usize,
}

impl LineCol {
    /// The line and column of byte `offset` in `source` (clamped to the end).
    pub fn of_offset(source: &str, offset: usize) -> Self {
        let offset = offset.min(source.len());
        let mut line = 1;
        let mut line_start = 0;
        for (index, byte) in source.as_bytes()[..offset].iter().enumerate() {
            if *byte == b'\n' {
                line += 1;
                line_start = index + 1;
            }
        }
        let col = source.get(line_start..offset).map_or(offset - line_start, |s| s.chars().count()) + 1;
        Self { line, col }
    }
}

impl fmt::Display for LineCol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// Where something was written: file (if known) and line:col.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SourceLocation {
    /// The file, when known.
    pub file: Option<String>,
    /// Line and column.
    pub at: LineCol,
}

impl fmt::Display for SourceLocation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.file {
            Some(file) => write!(f, "{file}:{}", self.at),
            None => write!(f, "{}", self.at),
        }
    }
}

/// An error in user-written text: where, what was expected, and the offending text.
///
/// Displays as `file:line:col: expected …, found `…``; `file` is set by whoever knows it.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub struct SourceError {
    /// The file, when known.
    pub file: Option<String>,
    /// Where the problem starts.
    pub location: LineCol,
    /// The byte span of the offending text.
    pub span: Span,
    /// What was expected (or what is wrong).
    pub expected: String,
    /// The offending text (shortened), empty at end of input.
    pub found: String,
}

impl SourceError {
    /// An error at `span` of `source`.
    pub fn new(source: &str, span: Span, expected: impl Into<String>) -> Self {
        let found: String = span.text(source).chars().take(60).collect();
        Self { file: None, location: LineCol::of_offset(source, span.start), span, expected: expected.into(), found }
    }

    /// Sets the file name (builder style).
    #[must_use]
    pub fn in_file(mut self, file: impl Into<String>) -> Self {
        self.file = Some(file.into());
        self
    }

    /// Shifts the error into an enclosing text: `outer` is the text this error's source was
    /// embedded in, starting at byte `offset` (e.g. a formula inside an XML attribute).
    #[must_use]
    pub fn relative_to(mut self, outer: &str, offset: usize) -> Self {
        self.span = Span::new(self.span.start + offset, self.span.end + offset);
        self.location = LineCol::of_offset(outer, self.span.start);
        self
    }
}

impl fmt::Display for SourceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{file}:")?;
        }
        write!(f, "{}: expected {}", self.location, self.expected)?;
        if self.found.is_empty() { f.write_str(", found end of input") } else { write!(f, ", found `{}`", self.found) }
    }
}
