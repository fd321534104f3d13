//! Polhemus ISOTRAK, ISOTRAK II and 3SPACE Tracker 16-bit binary records (command `f`).
//!
//! A record is 17 logical bytes — `0`, the station, a status byte, then x, y, z and the
//! quaternion q0…q3 as little-endian int16 counts — sent as 20 wire bytes: groups of 7 data
//! bytes with bit 7 stripped, each followed by a byte holding those bits. Only the record's
//! first byte has bit 7 set (the sync bit). Full scale ±32767 counts = ±166.32 cm
//! (65.48 in); quaternion components are counts / 32767.
//!
//! ```text
//! logical : 30 31 20 16 17 4E F8 64 0F FF 7F 00 00 00 00 00 00    x 30, y -10, z 20 cm
//! on wire : B0 31 20 16 17 4E 78 40 64 0F 7F 7F 00 00 00 04 00 00 00 00
//! ```
//!
//! See `README.md` beside this crate for sources and the choices made where the sources are
//! unconfirmed.

mod assemble;
mod error;
mod parse;
mod reader;
#[cfg(test)]
mod reference;
mod sniff;
mod writer;

pub use reader::PolhemusIsotrakBinaryReader;

kokkaku_model::register_format!(PolhemusIsotrakBinaryReader);
