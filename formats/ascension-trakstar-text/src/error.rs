//! The reader id and the diagnostics of the `PyTrak` log grammar, as [`ReadError`]s at line and
//! column.

use kokkaku_model::{ReadError, ReadErrorKind};

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "ascension-trakstar-text";

/// An error at byte `offset` of `text`, `len` bytes long.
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

/// An error about the file as a whole.
pub(crate) fn file(kind: ReadErrorKind, origin: &str, message: impl Into<String>) -> ReadError {
    ReadError::file(kind, ID, origin, message)
}
