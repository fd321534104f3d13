//! The nom error type of the record grammar, and the reader id used in diagnostic codes.

use nom::error::{ContextError, ErrorKind, ParseError};

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "polhemus-isotrak-binary";

/// A grammar failure: the input where it failed and what the rule expected there.
#[derive(Debug, PartialEq)]
pub(crate) struct RecordError<'a> {
    pub(crate) rest: &'a [u8],
    pub(crate) expected: &'static str,
}

impl<'a> ParseError<&'a [u8]> for RecordError<'a> {
    fn from_error_kind(input: &'a [u8], _kind: ErrorKind) -> Self {
        RecordError {
            rest: input,
            expected: "",
        }
    }

    fn append(_input: &'a [u8], _kind: ErrorKind, other: Self) -> Self {
        other
    }
}

impl<'a> ContextError<&'a [u8]> for RecordError<'a> {
    fn add_context(input: &'a [u8], ctx: &'static str, mut other: Self) -> Self {
        // Keep the innermost context: it names the thing closest to the fault.
        if other.expected.is_empty() {
            other.expected = ctx;
            other.rest = input;
        }
        other
    }
}

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = nom::IResult<&'a [u8], T, RecordError<'a>>;
