//! What labelling produces: a part (or none) for every sensor, the skeleton that joins the
//! present parts, and every warning. The engine fills it; reports and writers read it.

use std::collections::BTreeMap;

use crate::frame::SignedAxis;
use crate::part::Part;

/// One sensor's label.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorLabel {
    /// Position of the sensor in the file, 0-based.
    pub index: usize,
    /// The sensor's name as the file gives it.
    pub name: String,
    /// The part, or `None` where the engine could not decide (named in the warnings).
    pub part: Option<Part>,
    /// 0..1, from the margins of the decisions that gave this label.
    pub confidence: f64,
}

/// The result of labelling a take.
#[derive(Clone, Debug, PartialEq)]
pub struct Labeling {
    /// `robust` or `paper`.
    pub method: &'static str,
    /// One entry per sensor, in file order.
    pub sensors: Vec<SensorLabel>,
    /// Parts with no sensor, in canonical order.
    pub missing: Vec<Part>,
    /// Parent of each present part but the root (`hips`), among the present parts.
    pub skeleton: BTreeMap<Part, Part>,
    /// The axis of the recording's canonical frame that the labelling took as up (`+y` unless
    /// the file broke its convention).
    pub up: SignedAxis,
    /// Every departure from the paper's steps, every low-margin decision, every precondition
    /// not met, in the order they arose.
    pub warnings: Vec<String>,
}

impl Labeling {
    /// The sensor index labelled with `part`, if any.
    pub fn sensor_of(&self, part: Part) -> Option<usize> {
        self.sensors
            .iter()
            .find(|s| s.part == Some(part))
            .map(|s| s.index)
    }

    /// `true` when every sensor got a part.
    pub fn is_complete(&self) -> bool {
        self.sensors.iter().all(|s| s.part.is_some())
    }
}
