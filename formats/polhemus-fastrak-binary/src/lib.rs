//! Polhemus FASTRAK IEEE binary records ("format f").
//!
//! Each record is the same 3-byte ASCII header as the ASCII records — `0`, the station
//! number, the error byte — then every number of the station's output list as a 4-byte
//! little-endian IEEE single; space and CR LF items still emit their bytes. Positions in
//! inches (or centimetres), source frame x forward, y right, z down.
//!
//! ```text
//! 30 31 20  00 00 20 41  00 00 A0 C0  00 00 20 40     '0' '1' ' '  x 10, y -5, z 2.5 in
//!           00 00 34 42  00 00 20 C1  00 00 B4 42  0D 0A     az 45, el -10, roll 90; CR LF
//! ```
//!
//! See `README.md` beside this crate for sources and the choices made where the sources are
//! unconfirmed.

mod error;
mod fast;
mod parse;
mod reader;
#[cfg(test)]
mod reference;
mod sniff;
mod writer;

pub use reader::PolhemusFastrakBinaryReader;

kokkaku_model::register_format!(PolhemusFastrakBinaryReader);
