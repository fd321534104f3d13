//! Building blocks shared by kokkaku's reader crates.
//!
//! Only logic that several dialects really share lives here; everything dialect-specific stays
//! in its `formats/<id>` crate. The modules:
//!
//! - [`stations`]: frame assembly for interleaved multi-station streams (records arrive station
//!   after station, a repeated station starts a frame), with the tracker z-down axis turns;
//! - [`polhemus`]: the FASTRAK output-list item table (`O station,item,item,…`).

pub mod polhemus;
pub mod stations;
