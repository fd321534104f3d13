//! Biovision BVA (also distributed as VPM): per-segment world position and rotation, text.
//!
//! A file is a sequence of independent segment blocks, each a header of five lines and one
//! row of numbers per frame. There is no hierarchy: every segment is in world coordinates
//! (right-handed, y up). Rotations apply in Z-X-Y order, R = Rz·Rx·Ry.
//!
//! ```text
//! Segment: Hips
//! Frames: 2
//! Frame Time: 0.033333
//! XTRAN YTRAN ZTRAN XROT YROT ZROT XSCALE YSCALE ZSCALE
//! INCHES INCHES INCHES DEGREES DEGREES DEGREES PERCENT PERCENT PERCENT
//! 0.000000 38.500000 0.000000 0.000000 0.000000 0.000000 100.000000 100.000000 100.000000
//! 0.120000 38.450000 0.500000 1.500000 -2.000000 0.250000 100.000000 100.000000 100.000000
//! ```
//!
//! See `README.md` beside this crate for sources, the choices made where the dialect is
//! unconfirmed, and fixture provenance.

mod error;
mod parse;
mod reader;
mod sniff;
mod writer;

pub use reader::BvaReader;

kokkaku_model::register_format!(BvaReader);
