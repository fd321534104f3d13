//! The result type of the record grammar (its error is the shared `GrammarError`), and the
//! reader id used in diagnostic codes.

/// The reader id, used in diagnostic codes.
pub(crate) const ID: &str = "polhemus-liberty";

/// Result of a grammar rule.
pub(crate) type PResult<'a, T> = kokkaku_readkit::grammar::PResult<&'a [u8], T>;
