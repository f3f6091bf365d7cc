//! A reader for s-expressions with spans, shared by FOL conditions, action models and PDDL.
//!
//! Syntax: `(`, `)`, atoms (any run of characters other than whitespace, parentheses and `;`),
//! and `;` comments to the end of the line.

use crate::span::{SourceError, Span};

/// A parsed s-expression.
#[derive(Clone, Debug, PartialEq)]
pub enum SExpr {
    /// A symbol, variable (`?x`) or number, as written.
    Atom {
        /// The text.
        text: String,
        /// Where.
        span: Span,
    },
    /// A parenthesised list.
    List {
        /// The items.
        items: Vec<SExpr>,
        /// From `(` to `)`.
        span: Span,
    },
}

impl SExpr {
    /// Where this expression is.
    pub fn span(&self) -> Span {
        match self {
            Self::Atom { span, .. } | Self::List { span, .. } => *span,
        }
    }

    /// The atom text, if this is an atom.
    pub fn as_atom(&self) -> Option<&str> {
        match self {
            Self::Atom { text, .. } => Some(text),
            Self::List { .. } => None,
        }
    }

    /// The items, if this is a list.
    pub fn as_list(&self) -> Option<&[SExpr]> {
        match self {
            Self::List { items, .. } => Some(items),
            Self::Atom { .. } => None,
        }
    }

    /// The first item's text, lower-cased, when this is a list starting with an atom (its head).
    pub fn head(&self) -> Option<String> {
        self.as_list()?.first()?.as_atom().map(str::to_ascii_lowercase)
    }
}

/// The deepest nesting the reader accepts; deeper input is an error, not a stack overflow.
pub const MAX_DEPTH: usize = 512;

/// Reads every s-expression of `source`.
pub fn read_all(source: &str) -> Result<Vec<SExpr>, SourceError> {
    let mut reader = Reader { source, bytes: source.as_bytes(), pos: 0 };
    let mut items = Vec::new();
    loop {
        reader.skip_trivia();
        if reader.pos >= reader.bytes.len() {
            return Ok(items);
        }
        items.push(reader.read()?);
    }
}

/// Reads exactly one s-expression (trailing comments and whitespace allowed).
pub fn read_one(source: &str) -> Result<SExpr, SourceError> {
    let mut reader = Reader { source, bytes: source.as_bytes(), pos: 0 };
    reader.skip_trivia();
    if reader.pos >= reader.bytes.len() {
        return Err(SourceError::new(source, Span::new(reader.pos, reader.pos), "an expression"));
    }
    let expr = reader.read()?;
    reader.skip_trivia();
    if reader.pos < reader.bytes.len() {
        let end = reader.token_end(reader.pos);
        return Err(SourceError::new(source, Span::new(reader.pos, end), "end of input after one expression"));
    }
    Ok(expr)
}

struct Reader<'a> {
    source: &'a str,
    bytes: &'a [u8],
    pos: usize,
}

impl Reader<'_> {
    fn skip_trivia(&mut self) {
        while let Some(&byte) = self.bytes.get(self.pos) {
            if byte.is_ascii_whitespace() {
                self.pos += 1;
            } else if byte == b';' {
                while self.bytes.get(self.pos).is_some_and(|&b| b != b'\n') {
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
    }

    fn token_end(&self, start: usize) -> usize {
        let mut end = start;
        while let Some(&byte) = self.bytes.get(end) {
            if byte.is_ascii_whitespace() || matches!(byte, b'(' | b')' | b';') {
                break;
            }
            end += 1;
        }
        end.max((start + 1).min(self.bytes.len()))
    }

    /// Reads one expression iteratively (no recursion, so deep input cannot overflow the stack).
    fn read(&mut self) -> Result<SExpr, SourceError> {
        let mut stack: Vec<(usize, Vec<SExpr>)> = Vec::new();
        loop {
            self.skip_trivia();
            let Some(&byte) = self.bytes.get(self.pos) else {
                let open = stack.last().map_or(self.pos, |(start, _)| *start);
                return Err(SourceError::new(self.source, Span::new(open, open + 1), "`)` to close this `(`"));
            };
            let finished = match byte {
                b'(' => {
                    if stack.len() >= MAX_DEPTH {
                        return Err(SourceError::new(
                            self.source,
                            Span::new(self.pos, self.pos + 1),
                            format!("at most {MAX_DEPTH} nested parentheses"),
                        ));
                    }
                    stack.push((self.pos, Vec::new()));
                    self.pos += 1;
                    None
                }
                b')' => {
                    let Some((start, items)) = stack.pop() else {
                        return Err(SourceError::new(self.source, Span::new(self.pos, self.pos + 1), "an expression"));
                    };
                    self.pos += 1;
                    Some(SExpr::List { items, span: Span::new(start, self.pos) })
                }
                _ => {
                    let start = self.pos;
                    self.pos = self.token_end(start);
                    let text = self.source.get(start..self.pos).unwrap_or("").to_owned();
                    Some(SExpr::Atom { text, span: Span::new(start, self.pos) })
                }
            };
            if let Some(expr) = finished {
                match stack.last_mut() {
                    Some((_, items)) => items.push(expr),
                    None => return Ok(expr),
                }
            }
        }
    }
}
