//! The result type of the TRC header rules (its error is the shared `GrammarError`), and
//! helpers that build [`ReadError`]s.

use kokkaku_model::{ReadError, ReadErrorKind};

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "trc";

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
