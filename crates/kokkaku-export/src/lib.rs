//! Writers of kokkaku's outputs (BVH, labelled CSV, SVG): from a labelled recording to the
//! files today's tools open. Depends on the model only, never on a reader or the engine: the
//! caller hands over the cleaned recording, the labelling and the estimated
//! [`Skeleton`](kokkaku_model::Skeleton).
//!
//! - [`write_bvh`]: the labelled skeleton as BVH (layout in `shared/spec/cli.md`; missing
//!   segments absent or as virtual joints, [`MissingParts`]);
//! - [`write_csv`]: long-format labelled CSV in the canonical frame;
//! - [`render_skeleton`], [`render_step`]: SVG pictures, front and top views.

mod bvh;
mod csv;
mod motion;
mod svg;

pub use bvh::{
    BvhOptions, BvhUnit, DEFAULT_FRAME_TIME, joint_order, joint_order_with, write_bvh,
    write_bvh_bytes,
};
pub use csv::{CSV_HEADER, write_csv};
pub use kokkaku_model::MissingParts;
pub use motion::{Poses, fmt_num, push_num, up_rotation};
pub use svg::{GraphStep, render_skeleton, render_step, upright_frame};
