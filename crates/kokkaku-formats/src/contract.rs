//! The contract every reader keeps on any input, by reader id: the fuzz targets call
//! [`check_reader_contract`]. The contract itself is `kokkaku_readkit::contract`, so that the
//! reader crates' own property tests check the same thing without depending on the bundle.

use kokkaku_model::ReadOptions;
use kokkaku_readkit::contract::{HeapBound, check_contract};

pub use kokkaku_readkit::contract::{HEAP_BYTES_PER_INPUT_BYTE, HEAP_SLACK_BYTES};

/// Runs reader `id` on `data` (and its sniffer on the head) and checks the contract.
///
/// Returns a description of the first violation; an `Err` from the reader is fine.
pub fn check_reader_contract(id: &str, data: &[u8]) -> Result<(), String> {
    let reader = crate::registry()
        .get(id)
        .map_err(|e| format!("no reader `{id}`: {e}"))?;
    check_contract(reader, data, &ReadOptions::default(), HeapBound::CONTRACT)
}
