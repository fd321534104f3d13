//! The reader plug-in: what a dialect crate implements and registers.

use std::collections::BTreeMap;

use crate::error::{ReadError, WriteError};
use crate::frame::{AxisConvention, LengthUnit};
use crate::recording::Recording;

/// How many leading bytes of a file a sniffer may look at.
pub const SNIFF_LEN: usize = 4096;

/// What `kokkaku formats` shows of a reader.
#[derive(Debug, PartialEq, Eq)]
pub struct FormatInfo {
    /// Stable, kebab-case id (`bva`, `polhemus-fastrak-ascii`); used by `--format`.
    pub id: &'static str,
    /// Human name.
    pub name: &'static str,
    /// One-line description.
    pub description: &'static str,
    /// File endings the dialect is usually written with, lower case, without the dot. A hint
    /// that only breaks ties between equally confident sniffers.
    pub extensions: &'static [&'static str],
    /// `true` when the dialect carries orientations (6-DOF); `false` for positions only.
    pub orientations: bool,
}

/// How sure a sniffer is that a file is in its dialect: 1 (barely) to 255 (certain).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Confidence(pub u8);

impl Confidence {
    /// A signature was found and the header parses: as sure as a sniffer gets.
    pub const CERTAIN: Confidence = Confidence(255);
    /// The structure fits, but another dialect could share it.
    pub const LIKELY: Confidence = Confidence(160);
    /// Plausible, nothing more.
    pub const POSSIBLE: Confidence = Confidence(60);
}

/// Options every reader honours.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadOptions {
    /// Fail on any deviation instead of repairing historical quirks (resynchronising a damaged
    /// binary stream, accepting a short last row).
    pub strict: bool,
    /// Refuse files declaring more frames than this, so a header cannot cause a huge allocation.
    pub max_frames: usize,
    /// Refuse files declaring more sensors than this.
    pub max_sensors: usize,
    /// Dialect-specific settings (`key=value` from the command line, or a dialect description
    /// read by the CLI), sorted. Each reader's README lists the keys it knows.
    pub params: BTreeMap<String, String>,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            strict: false,
            max_frames: 10_000_000,
            max_sensors: 1024,
            params: BTreeMap::new(),
        }
    }
}

/// Options for a dialect's writer: the frame and units to write in.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct WriteOptions {
    /// Length unit to write; `None` for the dialect's own default.
    pub unit: Option<LengthUnit>,
    /// Axis convention to write in; `None` for the dialect's own. A convention other than the
    /// dialect's makes a file that breaks its format's convention, as legacy files often do.
    pub axes: Option<AxisConvention>,
    /// Dialect-specific settings, as for reading.
    pub params: BTreeMap<String, String>,
}

/// A reader for one historical dialect.
pub trait FormatReader: Send + Sync + 'static {
    /// What the reader is.
    fn info(&self) -> &'static FormatInfo;

    /// Looks at most at the first [`SNIFF_LEN`] bytes and answers how sure it is that they are
    /// in this dialect; `None` means "definitely not mine". Pure and allocation-free.
    fn sniff(&self, head: &[u8]) -> Option<Confidence>;

    /// Reads a whole file held in memory. `origin` names it in diagnostics only.
    fn read(&self, input: &[u8], origin: &str, opts: &ReadOptions) -> Result<Recording, ReadError>;

    /// `true` when [`write`](Self::write) is implemented.
    fn has_writer(&self) -> bool {
        false
    }

    /// Writes a recording in this dialect, such that [`read`](Self::read) gives the same
    /// samples back within the dialect's precision.
    fn write(&self, recording: &Recording, opts: &WriteOptions) -> Result<Vec<u8>, WriteError> {
        let _ = (recording, opts);
        Err(WriteError::NoWriter {
            format: self.info().id,
        })
    }
}

/// A registered reader; built by [`register_format!`](crate::register_format).
#[doc(hidden)]
pub struct ReaderEntry(pub &'static dyn FormatReader);

inventory::collect!(ReaderEntry);
