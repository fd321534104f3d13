//! The nom error type of the record grammar, and the reader id used in diagnostic codes.

use kokkaku_readkit::grammar::GrammarError;

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "polhemus-fastrak-binary";

/// A grammar failure: the input where it failed and what the rule expected there.
pub(crate) type RecordError<'a> = GrammarError<&'a [u8]>;

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = kokkaku_readkit::grammar::PResult<&'a [u8], T>;
