//! The reader id and the diagnostics of the ATC3DG record grammar, as [`ReadError`]s at byte offsets.

use kokkaku_model::{ReadError, ReadErrorKind};

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "ascension-trakstar";

/// An error at a byte offset of the stream.
pub(crate) fn at(
    kind: ReadErrorKind,
    origin: &str,
    offset: usize,
    message: impl Into<String>,
) -> ReadError {
    ReadError::binary(kind, ID, origin, offset, message)
}

/// An error about the stream as a whole.
pub(crate) fn file(kind: ReadErrorKind, origin: &str, message: impl Into<String>) -> ReadError {
    ReadError::file(kind, ID, origin, message)
}
