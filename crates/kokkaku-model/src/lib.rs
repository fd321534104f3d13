//! The shared vocabulary of kokkaku: what a reader produces, what the engine consumes.
//!
//! - [`Recording`]: sensors × frames in the canonical frame (right-handed, y up, metres),
//!   with per-sample validity and a record of what the reader converted from ([`SourceFrame`]).
//! - [`Part`]: the 15 body parts and the body plan that joins them.
//! - [`FormatReader`] and [`Registry`]: the plug-in trait every dialect crate implements,
//!   registered with [`register_format!`], and the probe that picks a reader for a file.
//! - [`ReadError`]: the one error type readers return, a miette diagnostic that names the file,
//!   the line and column (text) or byte offset (binary), and what was expected.
//!
//! This crate parses nothing and labels nothing.

mod error;
mod format;
mod frame;
mod labeling;
mod part;
mod recording;
mod registry;
mod skeleton;
mod summary;

pub use error::{Location, ProbeError, ReadError, ReadErrorKind, WriteError};
pub use format::{
    Confidence, FormatInfo, FormatReader, ReadOptions, ReaderEntry, SNIFF_LEN, WriteOptions,
};
pub use frame::{Axis, AxisConvention, EulerOrder, LengthUnit, SignedAxis, quat_from_euler_deg};
pub use labeling::{Labeling, SensorLabel};
pub use part::{Limb, Part, Side};
pub use recording::{Recording, Sensor, SourceFrame, rate_from_period_text};
pub use registry::{DuplicateFormatId, Registry};
pub use skeleton::{MissingParts, SensorPose, Skeleton, SkeletonJoint, VirtualJoint};
pub use summary::{RecordingSummary, SensorSummary};

/// Re-exports used by [`register_format!`]; not part of the public API.
#[doc(hidden)]
pub mod __private {
    pub use inventory;
}

/// Registers a reader with the global [`Registry`].
///
/// The argument is a `static`-promotable value of a type implementing [`FormatReader`],
/// usually a unit struct:
///
/// ```
/// use kokkaku_model::{Confidence, FormatInfo, FormatReader, ReadError, ReadOptions, Recording};
///
/// pub struct ExampleReader;
///
/// static INFO: FormatInfo = FormatInfo {
///     id: "example",
///     name: "Example",
///     description: "an example dialect",
///     extensions: &["ex"],
///     orientations: false,
/// };
///
/// impl FormatReader for ExampleReader {
///     fn info(&self) -> &'static FormatInfo {
///         &INFO
///     }
///     fn sniff(&self, head: &[u8]) -> Option<Confidence> {
///         head.starts_with(b"EXAMPLE").then_some(Confidence::CERTAIN)
///     }
///     fn read(&self, _: &[u8], origin: &str, _: &ReadOptions) -> Result<Recording, ReadError> {
///         Err(ReadError::file(kokkaku_model::ReadErrorKind::Unsupported, "example", origin, "an example"))
///     }
/// }
///
/// kokkaku_model::register_format!(ExampleReader);
///
/// let ids: Vec<_> = kokkaku_model::Registry::global().iter().map(|r| r.info().id).collect();
/// assert_eq!(ids, ["example"]);
/// ```
///
/// A crate that registers a reader must still be *named* by the binary (see
/// `kokkaku-formats/src/generated.rs`), or the linker drops it.
#[macro_export]
macro_rules! register_format {
    ($reader:expr) => {
        $crate::__private::inventory::submit! { $crate::ReaderEntry(&$reader) }
    };
}
