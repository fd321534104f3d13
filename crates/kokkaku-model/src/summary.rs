//! A small, serialisable description of a [`Recording`]: what `kokkaku inspect` prints and
//! what the reader snapshot tests pin. Floats are rounded so snapshots do not churn.

use serde::Serialize;

use crate::recording::Recording;

/// What a reader found in a file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RecordingSummary {
    /// Number of sensors.
    pub sensor_count: usize,
    /// Number of frames.
    pub frames: usize,
    /// Frames per second, rounded to 1e-4, if known.
    pub frame_rate_hz: Option<f64>,
    /// The file's length unit (`in`, `cm`, …).
    pub unit: String,
    /// How the file's axes map to the canonical frame.
    pub axes: String,
    /// The file axis that is up.
    pub up: String,
    /// `declared` when the file says its units/frame, `assumed` when the dialect's convention
    /// was taken.
    pub frame_source: &'static str,
    /// Whether the take carries orientations (6-DOF).
    pub orientations: bool,
    /// Per sensor, in file order.
    pub sensors: Vec<SensorSummary>,
    /// What the reader repaired or skipped.
    pub notes: Vec<String>,
}

/// One sensor in a [`RecordingSummary`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SensorSummary {
    /// 0-based position in the file.
    pub index: usize,
    /// Name as in the file.
    pub name: String,
    /// Samples the reader marked invalid.
    pub dropouts: usize,
    /// First valid position, canonical metres, rounded to 1e-4.
    pub first_position: Option<[f64; 3]>,
}

/// Rounds to 4 decimals, mapping −0 to 0.
fn round4(v: f64) -> f64 {
    let r = (v * 1e4).round() / 1e4;
    if r == 0.0 { 0.0 } else { r }
}

impl Recording {
    /// A summary for reports and snapshots.
    ///
    /// ```
    /// use kokkaku_model::{Recording, Sensor, SourceFrame};
    /// let mut r = Recording::new(SourceFrame::canonical());
    /// r.sensors.push(Sensor::new("S1", 5, true));
    /// let s = r.summary();
    /// assert_eq!((s.sensor_count, s.frames, s.up.as_str()), (1, 5, "+y"));
    /// ```
    pub fn summary(&self) -> RecordingSummary {
        RecordingSummary {
            sensor_count: self.sensors.len(),
            frames: self.frame_count(),
            frame_rate_hz: self.frame_rate.map(round4),
            unit: self.source.unit.short_name(),
            axes: self.source.axes.to_string(),
            up: self.source.axes.file_up().to_string(),
            frame_source: if self.source.declared {
                "declared"
            } else {
                "assumed"
            },
            orientations: self.has_orientations(),
            sensors: self
                .sensors
                .iter()
                .enumerate()
                .map(|(index, s)| SensorSummary {
                    index,
                    name: s.name.clone(),
                    dropouts: s.invalid_count(),
                    first_position: s
                        .positions
                        .iter()
                        .zip(&s.valid)
                        .find(|(_, v)| **v)
                        .map(|(p, _)| [round4(p.x), round4(p.y), round4(p.z)]),
                })
                .collect(),
            notes: self.reader_notes.clone(),
        }
    }
}
