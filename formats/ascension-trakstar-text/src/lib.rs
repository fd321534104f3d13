//! Ascension trakSTAR / driveBAY text logs as the common logging tools write them from the
//! ATC3DG records: `PyTrak` (and its Expyriment `.xpd` data files) — `#` comment lines, a header
//! row, then one row per sensor per sample (long format).
//!
//! ```text
//! # Motion tracking data recorded with `PyTrak` interface 0.2
//! time,sensor,x,y,z,a,e,r,quality
//! 0.000,1,20.0000,0.0000,-28.0000,12.5000,10.0000,0.0000,3
//! 0.000,2,21.0000,4.0000,4.0000,-30.0000,9.5000,1.0000,2
//! ```
//!
//! The older Expyriment form has a `subject_id` first column and positions only:
//!
//! ```text
//! #Expyriment 0.7.0 (Revision 7a6b73d; Python 2.7.3), .trakStar_data.xpd-file, coding: cp1252
//! subject_id,time,sensor,x,y,z
//! None,2533,0,-12.55078125,1.1162109375,-3.8671875
//! ```
//!
//! See `README.md` beside this crate for sources, reader options and choices.

mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::AscensionTrakstarTextReader;

kokkaku_model::register_format!(AscensionTrakstarTextReader);
