//! The nom error type of the BVA grammar, and its conversion into a [`ReadError`].

use kokkaku_model::{ReadError, ReadErrorKind};
use kokkaku_readkit::grammar::GrammarError;

/// The reader id, used in diagnostics codes.
pub(crate) const ID: &str = "bva";

/// A grammar failure: the input where it failed and what the rule expected there.
pub(crate) type BvaError<'a> = GrammarError<&'a str>;

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = kokkaku_readkit::grammar::PResult<&'a str, T>;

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
