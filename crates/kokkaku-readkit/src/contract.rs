//! The contract every reader keeps on any input, as one checkable function: the fuzz targets
//! (through `kokkaku_formats::check_reader_contract`) and the readers' property tests call it.
//!
//! On any bytes a reader must return `Ok` or `Err` without panicking (a panic is the fuzzer's
//! signal), an `Err` must say something, and an `Ok` recording must keep the model's
//! invariants and take heap memory bounded by the input size (a header may lie about its
//! counts; allocations must not follow it).

use kokkaku_model::{FormatReader, ReadOptions, SNIFF_LEN};

/// How many heap bytes a recording may take per input byte. The densest dialects pack a
/// 6-DOF sample (56 bytes of `DVec3` + `DQuat`, plus validity and status) into 6 bytes
/// (Ascension POSITION/ANGLES); 64 leaves room for that.
pub const HEAP_BYTES_PER_INPUT_BYTE: usize = 64;

/// Slack for tiny inputs (names, vectors' first allocations).
pub const HEAP_SLACK_BYTES: usize = 64 * 1024;

/// The most heap a recording read from some input may take: `per_input_byte` × the input
/// length + `slack`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HeapBound {
    /// Heap bytes allowed per input byte.
    pub per_input_byte: usize,
    /// Heap bytes allowed on top, for tiny inputs.
    pub slack: usize,
}

impl HeapBound {
    /// The bound the fuzz targets hold every reader to.
    pub const CONTRACT: HeapBound = HeapBound {
        per_input_byte: HEAP_BYTES_PER_INPUT_BYTE,
        slack: HEAP_SLACK_BYTES,
    };

    /// The bound for an input of `len` bytes.
    ///
    /// ```
    /// use kokkaku_readkit::contract::HeapBound;
    ///
    /// let b = HeapBound { per_input_byte: 64, slack: 4096 };
    /// assert_eq!(b.for_input(10), 4736);
    /// ```
    pub fn for_input(self, len: usize) -> usize {
        self.per_input_byte * len + self.slack
    }
}

/// Runs `reader` on `data` with `opts` (and its sniffer on the head) and checks the contract
/// against `bound`.
///
/// Returns a description of the first violation; an `Err` from the reader is fine when it
/// says something.
pub fn check_contract(
    reader: &dyn FormatReader,
    data: &[u8],
    opts: &ReadOptions,
    bound: HeapBound,
) -> Result<(), String> {
    let id = reader.info().id;
    let _ = reader.sniff(&data[..data.len().min(SNIFF_LEN)]);
    let recording = match reader.read(data, "fuzz", opts) {
        Ok(recording) => recording,
        Err(e) if e.to_string().is_empty() => {
            return Err(format!("`{id}` failed with an empty message"));
        }
        Err(_) => return Ok(()),
    };
    recording.check_invariants()?;
    let limit = bound.for_input(data.len());
    if recording.heap_bytes() > limit {
        return Err(format!(
            "`{id}` built {} heap bytes from {} input bytes (bound {limit})",
            recording.heap_bytes(),
            data.len()
        ));
    }
    Ok(())
}
