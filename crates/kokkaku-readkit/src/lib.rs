//! Building blocks shared by kokkaku's reader crates.
//!
//! Only logic that several dialects really share lives here; everything dialect-specific stays
//! in its `formats/<id>` crate. The modules:
//!
//! - [`stations`]: frame assembly for interleaved multi-station streams (records arrive station
//!   after station, a repeated station starts a frame), with the tracker z-down axis turns
//!   and [`stations::rotate_quat`];
//! - [`polhemus`]: the FASTRAK output-list item table (`O station,item,item,…`) and the
//!   inches-or-centimetres guess;
//! - [`ascension`]: the orientation words of the Ascension binary records;
//! - [`rotation`]: fast Euler-angle → quaternion conversion (one sample or a whole take);
//! - [`grammar`]: the nom error type of the reader grammars (where a rule failed, what it
//!   expected);
//! - [`numbers`]: the text dialects' exact fast float scanner (bit-identical to `str::parse`,
//!   the standard parser as fallback), a byte search, and cells shortened for messages;
//! - [`text`]: classic Mac line ends (a lone CR) read as LF, and code-page bytes in `#`
//!   comments read as `?`, offsets kept; the words tools print for a missing value;
//! - [`clean_stream`]: the FASTRAK binary and LIBERTY readers' clean-stream conversion: a
//!   block of one station's loaded records into its sample arrays, and the tracks' finish;
//! - [`contract`]: the contract every reader keeps on any input, checked by the fuzz targets
//!   and the property tests;
//! - `testing` (feature `testing`, dev-dependencies only): the fixture-snapshot and robustness
//!   test kit.

pub mod ascension;
pub mod clean_stream;
pub mod contract;
pub mod grammar;
pub mod numbers;
pub mod polhemus;
pub mod rotation;
pub mod stations;
#[cfg(feature = "testing")]
pub mod testing;
pub mod text;
