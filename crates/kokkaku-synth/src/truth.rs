//! The right answer beside every generated take: each sensor's part, the joint centres over
//! time, each sensor's joints in its own frame, and the artefact bursts; with its small YAML
//! file form (`<stem>.truth.yaml`).
//!
//! To keep the files small, joint centres are stored for a subsample of frames (at most
//! [`TRUTH_FRAMES`], evenly spaced, always including frame 0), rounded to 0.1 mm, each as one
//! `"x y z"` string. Lengths are metres in the generator's canonical frame (right-handed,
//! y up, origin at the transmitter); `written` says which unit and axes the take's file was
//! written in, so a reading that honours the file's convention lands in the same frame.

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;
use kokkaku_model::Part;
use serde::{Deserialize, Serialize};

use crate::artefacts::ArtefactEvent;

/// At most this many frames of joint centres go into a truth file.
pub const TRUTH_FRAMES: usize = 30;

/// One sensor's truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorTruth {
    /// The name in the file.
    pub name: String,
    /// The part it is strapped to.
    pub part: Part,
    /// The joints of its segment (its proximal joint and its children's), in the sensor's own
    /// frame, metres: the points a joint fit should find (constant over the take).
    pub joints_local: BTreeMap<String, DVec3>,
}

/// The right answer for one take.
#[derive(Clone, Debug, PartialEq)]
pub struct Truth {
    /// The part of every sensor, in file order.
    pub parts: Vec<Part>,
    /// Per sensor, in file order: name, part and joints in its frame.
    pub sensors: Vec<SensorTruth>,
    /// The frames that [`joints`](Self::joints) holds (all frames in memory after
    /// [`generate`](crate::generate); a subsample after [`Truth::from_yaml`]).
    pub joint_frames: Vec<usize>,
    /// Joint name → position at each of [`joint_frames`](Self::joint_frames), canonical frame,
    /// metres. Names as [`joint_name`](crate::joint_name) gives them.
    pub joints: BTreeMap<String, Vec<DVec3>>,
    /// Height of the floor (y) in the canonical frame.
    pub floor_y: f64,
    /// The artefact bursts applied to the recording, sorted.
    pub artefacts: Vec<ArtefactEvent>,
    /// Free facts about the take (`motion`, `seed`, `height_m`, `rate_hz`, `frames`,
    /// `written_unit`, `written_axes`, `source`), sorted.
    pub info: BTreeMap<String, String>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TruthFile {
    info: BTreeMap<String, String>,
    floor_y: f64,
    sensors: Vec<SensorFile>,
    /// Space-separated frame indices (one line rather than one YAML item each).
    joint_frames: String,
    joints: BTreeMap<String, Vec<String>>,
    #[serde(default)]
    artefacts: Vec<ArtefactEvent>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    name: String,
    part: Part,
    joints_local: BTreeMap<String, String>,
}

/// The error of reading a truth file.
#[derive(Debug)]
pub struct TruthError(pub String);

impl std::fmt::Display for TruthError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TruthError {}

fn fmt_vec(v: DVec3) -> String {
    // Round first, so that -0.00004 prints as 0.0000, not -0.0000.
    let r = |x: f64| {
        let y = (x * 1e4).round() / 1e4;
        if y == 0.0 { 0.0 } else { y }
    };
    format!("{:.4} {:.4} {:.4}", r(v.x), r(v.y), r(v.z))
}

fn parse_vec(s: &str) -> Result<DVec3, TruthError> {
    let xs: Vec<f64> = s
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .map_err(|e| TruthError(format!("bad vector `{s}`: {e}")))?;
    match xs[..] {
        [x, y, z] => Ok(DVec3::new(x, y, z)),
        _ => Err(TruthError(format!("expected three numbers, got `{s}`"))),
    }
}

impl Truth {
    /// The number of sensors.
    pub fn sensor_count(&self) -> usize {
        self.parts.len()
    }

    /// The part of the sensor with this name.
    pub fn part_of(&self, name: &str) -> Option<Part> {
        self.sensors.iter().find(|s| s.name == name).map(|s| s.part)
    }

    /// The true position of the joint a skeleton places for `part` (its proximal joint; the
    /// hips' is midway between the hip joints) at the `k`-th of
    /// [`joint_frames`](Self::joint_frames). `None` where the truth holds no such joint.
    pub fn joint_of(&self, part: Part, k: usize) -> Option<DVec3> {
        let at = |name: &str| self.joints.get(name)?.get(k).copied();
        if part == Part::Hips {
            Some((at("left_hip")? + at("right_hip")?) / 2.0)
        } else {
            at(crate::joint_name(part))
        }
    }

    /// The truth file: YAML, joint centres subsampled and rounded (see the module doc).
    ///
    /// # Panics
    ///
    /// Never in practice: the file is plain maps, lists, strings and numbers, which always
    /// serialise.
    pub fn to_yaml(&self) -> String {
        let n = self.joint_frames.len();
        let keep: Vec<usize> = if n > TRUTH_FRAMES {
            let step = n.div_ceil(TRUTH_FRAMES);
            (0..n).step_by(step).collect()
        } else {
            (0..n).collect()
        };
        let file = TruthFile {
            info: self.info.clone(),
            floor_y: (self.floor_y * 1e4).round() / 1e4,
            sensors: self
                .sensors
                .iter()
                .map(|s| SensorFile {
                    name: s.name.clone(),
                    part: s.part,
                    joints_local: s
                        .joints_local
                        .iter()
                        .map(|(k, v)| (k.clone(), fmt_vec(*v)))
                        .collect(),
                })
                .collect(),
            joint_frames: keep
                .iter()
                .map(|&i| self.joint_frames[i].to_string())
                .collect::<Vec<_>>()
                .join(" "),
            joints: self
                .joints
                .iter()
                .map(|(k, v)| (k.clone(), keep.iter().map(|&i| fmt_vec(v[i])).collect()))
                .collect(),
            artefacts: self.artefacts.clone(),
        };
        let mut out = String::from(
            "# Truth for a generated take (cargo xtask fixtures); see kokkaku-synth's truth module.\n",
        );
        out.push_str(
            &serde_yaml::to_string(&file)
                .expect("plain maps, vectors, strings and numbers always serialise"),
        );
        out
    }

    /// Parses a truth file.
    pub fn from_yaml(text: &str) -> Result<Truth, TruthError> {
        let file: TruthFile =
            serde_yaml::from_str(text).map_err(|e| TruthError(format!("truth file: {e}")))?;
        let sensors = file
            .sensors
            .into_iter()
            .map(|s| {
                Ok(SensorTruth {
                    name: s.name,
                    part: s.part,
                    joints_local: s
                        .joints_local
                        .iter()
                        .map(|(k, v)| Ok((k.clone(), parse_vec(v)?)))
                        .collect::<Result<_, TruthError>>()?,
                })
            })
            .collect::<Result<Vec<_>, TruthError>>()?;
        let joint_frames: Vec<usize> = file
            .joint_frames
            .split_whitespace()
            .map(str::parse)
            .collect::<Result<_, _>>()
            .map_err(|e| TruthError(format!("bad joint_frames: {e}")))?;
        let mut joints = BTreeMap::new();
        for (k, v) in file.joints {
            if v.len() != joint_frames.len() {
                return Err(TruthError(format!(
                    "joint `{k}` has {} positions for {} frames",
                    v.len(),
                    joint_frames.len()
                )));
            }
            let ps = v.iter().map(|s| parse_vec(s)).collect::<Result<_, _>>()?;
            joints.insert(k, ps);
        }
        Ok(Truth {
            parts: sensors.iter().map(|s| s.part).collect(),
            sensors,
            joint_frames,
            joints,
            floor_y: file.floor_y,
            artefacts: file.artefacts,
            info: file.info,
        })
    }
}

/// Reads a truth file (`<stem>.truth.yaml`): the helper the engine's label and truth tests use.
///
/// # Panics
///
/// If the file cannot be read or parsed: it is meant for tests, where that is a failure.
pub fn read_truth(path: impl AsRef<Path>) -> Truth {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read truth file {}: {e}", path.display()));
    Truth::from_yaml(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The truth file beside a take: `dir/stem.ext` → `dir/stem.truth.yaml`.
pub fn truth_path(take: &Path) -> std::path::PathBuf {
    let stem = take
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    take.with_file_name(format!("{stem}.truth.yaml"))
}
