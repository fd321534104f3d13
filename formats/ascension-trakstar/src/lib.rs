//! Ascension 3D Guidance trakSTAR / driveBAY / medSAFE: binary dumps of the ATC3DG library's
//! `DOUBLE_POSITION_ANGLES_TIME_Q_RECORD`s, as a host program writes them with `fwrite`.
//!
//! Each record is x, y, z (inches, or millimetres with the METRIC system parameter),
//! azimuth, elevation, roll (degrees) and time (seconds since the Unix epoch) as little-endian
//! doubles, then the quality as a little-endian `u16`: 58 bytes packed, 64 bytes with the C
//! struct's padding. Sensors are interleaved frame by frame (sensor 0, 1, …, then the next
//! frame); sensors of one frame share the time stamp.
//!
//! ```text
//! 00 00 00 00 00 00 24 40   x = 10.0
//! …                         y, z, a, e, r, time
//! 05 00                     quality = 5
//! 00 00 00 00 00 00         padding (64-byte records)
//! ```
//!
//! See `README.md` beside this crate for sources, reader options and choices.

mod error;
mod parse;
mod reader;
#[cfg(test)]
mod reference;
mod sniff;
mod writer;

pub use reader::AscensionTrakstarReader;

kokkaku_model::register_format!(AscensionTrakstarReader);
