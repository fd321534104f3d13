//! The nom error type of the BVA grammar, and its conversion into a [`ReadError`].

use kokkaku_model::{ReadError, ReadErrorKind};
use nom::error::{ContextError, ErrorKind, FromExternalError, ParseError};

/// The reader id, used in diagnostics codes.
pub(crate) const ID: &str = "bva";

/// A grammar failure: the input where it failed and what the rule expected there.
#[derive(Debug, PartialEq)]
pub(crate) struct BvaError<'a> {
    pub(crate) rest: &'a str,
    pub(crate) expected: &'static str,
}

impl<'a> ParseError<&'a str> for BvaError<'a> {
    fn from_error_kind(input: &'a str, _kind: ErrorKind) -> Self {
        BvaError {
            rest: input,
            expected: "",
        }
    }

    fn append(_input: &'a str, _kind: ErrorKind, other: Self) -> Self {
        other
    }
}

impl<'a> ContextError<&'a str> for BvaError<'a> {
    fn add_context(input: &'a str, ctx: &'static str, mut other: Self) -> Self {
        // Keep the innermost context: it names the thing closest to the fault.
        if other.expected.is_empty() {
            other.expected = ctx;
            other.rest = input;
        }
        other
    }
}

impl<'a, E> FromExternalError<&'a str, E> for BvaError<'a> {
    fn from_external_error(input: &'a str, _kind: ErrorKind, _e: E) -> Self {
        BvaError {
            rest: input,
            expected: "",
        }
    }
}

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = nom::IResult<&'a str, T, BvaError<'a>>;

/// A syntax error at `offset` of `text`, `len` bytes long.
pub(crate) fn syntax(
    origin: &str,
    text: &str,
    offset: usize,
    len: usize,
    message: impl Into<String>,
) -> ReadError {
    ReadError::text(
        ReadErrorKind::Syntax,
        ID,
        origin,
        text,
        offset,
        len,
        message,
    )
}
