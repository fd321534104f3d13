//! The nom error type of the table header and dialect rules, and helpers that build [`ReadError`]s.

use kokkaku_model::{ReadError, ReadErrorKind};
use nom::error::{ContextError, ErrorKind, ParseError};

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "table";

/// A grammar failure: the input where it failed and what the rule expected there.
#[derive(Debug, PartialEq)]
pub(crate) struct TableError<'a> {
    pub(crate) rest: &'a str,
    pub(crate) expected: &'static str,
}

impl<'a> ParseError<&'a str> for TableError<'a> {
    fn from_error_kind(input: &'a str, _kind: ErrorKind) -> Self {
        TableError {
            rest: input,
            expected: "",
        }
    }

    fn append(_input: &'a str, _kind: ErrorKind, other: Self) -> Self {
        other
    }
}

impl<'a> ContextError<&'a str> for TableError<'a> {
    fn add_context(input: &'a str, ctx: &'static str, mut other: Self) -> Self {
        // Keep the innermost context: it names the thing closest to the fault.
        if other.expected.is_empty() {
            other.expected = ctx;
            other.rest = input;
        }
        other
    }
}

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = nom::IResult<&'a str, T, TableError<'a>>;

/// An error of `kind` at `offset` of `text`, `len` bytes long.
pub(crate) fn at(
    kind: ReadErrorKind,
    origin: &str,
    text: &str,
    offset: usize,
    len: usize,
    message: impl Into<String>,
) -> ReadError {
    ReadError::text(kind, ID, origin, text, offset, len, message)
}

/// A syntax error at `offset` of `text`, `len` bytes long.
pub(crate) fn syntax(
    origin: &str,
    text: &str,
    offset: usize,
    len: usize,
    message: impl Into<String>,
) -> ReadError {
    at(ReadErrorKind::Syntax, origin, text, offset, len, message)
}

/// A cell shortened for a message, so a runaway cell does not flood the diagnostic.
pub(crate) fn shorten(s: &str) -> String {
    if s.chars().count() > 24 {
        let head: String = s.chars().take(24).collect();
        format!("{head}…")
    } else {
        s.to_owned()
    }
}
