//! The nom error type the reader grammars share: where a rule failed and what it expected
//! there, the innermost `context` winning. A reader turns it into a located
//! [`ReadError`](kokkaku_model::ReadError) (the offset is the length of the input minus the
//! length of [`GrammarError::rest`]).
//!
//! ```
//! use kokkaku_readkit::grammar::{GrammarError, PResult};
//! use nom::{Parser, bytes::complete::tag, error::context};
//!
//! fn greeting(input: &str) -> PResult<&str, &str> {
//!     context("`hello`", tag("hello")).parse(input)
//! }
//!
//! let Err(nom::Err::Error(e)) = greeting("help") else { panic!() };
//! assert_eq!(e, GrammarError { rest: "help", expected: "`hello`" });
//! ```

use nom::error::{ContextError, ErrorKind, FromExternalError, ParseError};

/// A grammar failure: the input where it failed and what the rule expected there (empty when
/// no `context` named it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GrammarError<I> {
    /// The input from the fault on.
    pub rest: I,
    /// What was expected there.
    pub expected: &'static str,
}

impl<I> ParseError<I> for GrammarError<I> {
    fn from_error_kind(input: I, _kind: ErrorKind) -> Self {
        GrammarError {
            rest: input,
            expected: "",
        }
    }

    fn append(_input: I, _kind: ErrorKind, other: Self) -> Self {
        other
    }
}

impl<I> ContextError<I> for GrammarError<I> {
    fn add_context(input: I, ctx: &'static str, mut other: Self) -> Self {
        // Keep the innermost context: it names the thing closest to the fault.
        if other.expected.is_empty() {
            other.expected = ctx;
            other.rest = input;
        }
        other
    }
}

impl<I, E> FromExternalError<I, E> for GrammarError<I> {
    fn from_external_error(input: I, _kind: ErrorKind, _e: E) -> Self {
        GrammarError {
            rest: input,
            expected: "",
        }
    }
}

/// Result of a grammar rule over input `I`.
pub type PResult<I, T> = nom::IResult<I, T, GrammarError<I>>;
