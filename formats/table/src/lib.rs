//! Plain delimited tables (CSV, TSV, whitespace) of sensor positions and orientations: the
//! generic reader for lab logs of tracker data, laid out by the header or by a small YAML
//! dialect description.
//!
//! Wide tables have one row per frame and per-sensor columns; long tables one row per sensor
//! and frame with a sensor column:
//!
//! ```text
//! Time,w1,x1,y1,z1,loc1_x,loc1_y,loc1_z
//! 1402318871.21,0.7071,0,0,0.7071,12.1,3.4,-5.6
//!
//! frame,sensor,x,y,z,az,el,ro
//! 0,1,12.1,3.4,-5.6,90,0,0
//! 0,2,10.0,2.0,-4.0,0,45,0
//! ```
//!
//! See `README.md` beside this crate for the column-name heuristics, the dialect grammar, the
//! reader options, and fixture provenance.

mod columns;
mod dialect;
mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::TableReader;

kokkaku_model::register_format!(TableReader);
