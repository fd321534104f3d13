//! Ascension Flock of Birds, pcBIRD and serial MotionStar: the RS-232 "Bird protocol" stream.
//!
//! Each record is a run of 14-bit two's-complement words, sent LS byte first; bit 7 of the
//! first byte of a record (the phasing bit) is set, of every other byte clear. The output mode
//! decides the words (POSITION, ANGLES, MATRIX, QUATERNION and their POSITION/ combinations);
//! an optional button byte and, in group mode, the bird's address byte follow. Positions are
//! counts of a 36, 72 or 144 inch full scale, in the transmitter frame (x forward, y right,
//! z down). The constructed POSITION/ANGLES example of the spec notes (x=10, y=−5, z=2.5 in,
//! az=45°, el=−10°, roll=90°, 36 in scale):
//!
//! ```text
//! E3 11 0E 77 39 04 00 10 39 7C 00 20
//! ```
//!
//! A raw dump says neither its mode nor its scale: the reader detects the record length from
//! the phasing-bit period and the scale from the size of the body, and says so in
//! `reader_notes`. See `README.md` beside this crate for sources, reader options and the
//! choices made where the sources are unconfirmed.

mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::AscensionBirdReader;

kokkaku_model::register_format!(AscensionBirdReader);
