//! Polhemus LIBERTY, PATRIOT (and LIBERTY LATUS, MINUTEMAN, PATRIOT LATUS) binary records.
//!
//! Each record is an 8-byte header — a two-letter preamble (`LY`, `PA`, `LU`, `MM`, `PL`),
//! the station (binary, 1-based), the initiating command, an error byte, a reserved byte and
//! the response size (u16, little-endian) — then the items of the station's output list:
//! little-endian IEEE floats (position in inches, quaternion W first or Euler angles),
//! u32 timestamp and buttons, a trailing space.
//!
//! ```text
//! 4C 59 01 50 00 00 1D 00                       LY, station 1, 'P', no error, 29 bytes
//! 00 00 48 41  00 00 50 C0  00 00 00 41         x 12.5, y -3.25, z 8.0 in
//! 00 00 80 3F  00 00 00 00  00 00 00 00  00 00 00 00   quaternion 1, 0, 0, 0
//! 20                                            space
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

pub use reader::PolhemusLibertyReader;

kokkaku_model::register_format!(PolhemusLibertyReader);
