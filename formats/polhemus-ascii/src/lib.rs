//! Polhemus FASTRAK, ISOTRAK and 3SPACE ASCII records ("format F", the default output).
//!
//! Each line is one station's record: `0`, the station number, the error byte (a space when
//! the device saw no fault), then the items of the station's output list as fixed-width
//! numbers (7 characters in original precision, 13 in extended precision), then CR LF.
//! Stations interleave frame by frame. Positions are in inches (or centimetres) in the
//! source frame, x forward, y right, z down; angles are azimuth, elevation, roll in degrees.
//!
//! ```text
//! 01   10.25  -5.00   2.50  45.00 -10.00  90.00
//! 02   -3.10  12.00  18.75 170.25  -2.50   0.00
//! ```
//!
//! See `README.md` beside this crate for sources, the output lists it recognises, the reader
//! options and the choices made where the sources are unconfirmed.

mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::PolhemusAsciiReader;

kokkaku_model::register_format!(PolhemusAsciiReader);
