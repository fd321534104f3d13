//! The nom error type of the table header and dialect rules, and helpers that build [`ReadError`]s.

use kokkaku_model::{ReadError, ReadErrorKind};
use kokkaku_readkit::grammar::GrammarError;

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "table";

/// A grammar failure: the input where it failed and what the rule expected there.
pub(crate) type TableError<'a> = GrammarError<&'a str>;

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = kokkaku_readkit::grammar::PResult<&'a str, T>;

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
