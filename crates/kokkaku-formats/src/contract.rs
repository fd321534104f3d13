//! The contract every reader keeps on any input, as one checkable function: the fuzz targets
//! and property tests call it.
//!
//! On any bytes a reader must return `Ok` or `Err` without panicking (a panic is the fuzzer's
//! signal), and an `Ok` recording must keep the model's invariants and take heap memory
//! bounded by the input size (a header may lie about its counts; allocations must not
//! follow it).

use kokkaku_model::{ReadOptions, SNIFF_LEN};

/// How many heap bytes a recording may take per input byte. The densest dialects pack a
/// 6-DOF sample (56 bytes of `DVec3` + `DQuat`, plus validity and status) into 6 bytes
/// (Ascension POSITION/ANGLES); 64 leaves room for that.
pub const HEAP_BYTES_PER_INPUT_BYTE: usize = 64;

/// Slack for tiny inputs (names, vectors' first allocations).
pub const HEAP_SLACK_BYTES: usize = 64 * 1024;

/// Runs reader `id` on `data` (and its sniffer on the head) and checks the contract.
///
/// Returns a description of the first violation; an `Err` from the reader is fine.
pub fn check_reader_contract(id: &str, data: &[u8]) -> Result<(), String> {
    let reader = crate::registry()
        .get(id)
        .map_err(|e| format!("no reader `{id}`: {e}"))?;
    let _ = reader.sniff(&data[..data.len().min(SNIFF_LEN)]);
    let Ok(recording) = reader.read(data, "fuzz", &ReadOptions::default()) else {
        return Ok(());
    };
    recording.check_invariants()?;
    let bound = HEAP_BYTES_PER_INPUT_BYTE * data.len() + HEAP_SLACK_BYTES;
    if recording.heap_bytes() > bound {
        return Err(format!(
            "`{id}` built {} heap bytes from {} input bytes (bound {bound})",
            recording.heap_bytes(),
            data.len()
        ));
    }
    Ok(())
}
