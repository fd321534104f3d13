//! Motion Analysis TRC: marker positions per frame, TAB-separated text, no orientations.
//!
//! Five header lines (file type; header keys; their values, `Units` among them; `Frame#`,
//! `Time` and the marker names, each followed by two empty cells; the coordinate labels),
//! an optional blank line, then one row per frame: frame number, time in seconds, and X Y Z
//! per marker. An empty cell or `NaN` is a marker the cameras did not see.
//!
//! ```text
//! (TAB-separated in real files; shown here with spaces)
//! PathFileType  4  (X/Y/Z)  walk.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//! 60.00  60.00  2  2  mm  60.00  1  2
//! Frame#  Time  LASI      RASI
//!     X1  Y1  Z1  X2  Y2  Z2
//!
//! 1  0.00000  120.5  950.2  35.1  -118.9  951.0  33.8
//! 2  0.01667  121.0  949.8  38.4
//! ```
//!
//! See `README.md` beside this crate for sources, the choices made where the dialect is
//! unconfirmed, the reader options, and fixture provenance.

mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::TrcReader;

kokkaku_model::register_format!(TrcReader);
