//! The bundle: links every reader crate under `formats/` so their `register_format!` entries
//! survive linking, and holds the cross-format tests (sniff matrix, fixture coverage).
//!
//! A binary that wants every reader names this crate (`use kokkaku_formats as _;`) and then
//! asks [`registry`] (or [`kokkaku_model::Registry::global`]).

mod contract;
mod generated;

pub use contract::{HEAP_BYTES_PER_INPUT_BYTE, HEAP_SLACK_BYTES, check_reader_contract};

/// The global registry, with every reader of this bundle linked in.
pub fn registry() -> &'static kokkaku_model::Registry {
    kokkaku_model::Registry::global()
}
