//! The bundle: links every reader crate under `formats/` so their `register_format!` entries
//! survive linking, and holds the cross-format tests (sniff matrix, fixture coverage).
//!
//! A binary that wants every reader names this crate (`use kokkaku_formats as _;`) and then
//! asks [`registry`] (or [`kokkaku_model::Registry::global`]).

mod generated;

/// The global registry, with every reader of this bundle linked in.
pub fn registry() -> &'static kokkaku_model::Registry {
    kokkaku_model::Registry::global()
}
