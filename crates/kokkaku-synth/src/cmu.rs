//! Real motion: a small BVH reader (hierarchy and motion, enough for the CMU clips) and
//! virtual 6-DOF sensors strapped part-way along the bones of its forward kinematics, with
//! the hierarchy thrown away, so the right labelling of a real performance is known.
//!
//! The CMU clips (cgspeed's BVH conversion) are in CMU units of about 0.0564 m, y up, the
//! rest pose facing +z. Our parts map to BVH joints by name, first match wins:
//! hips `Hips`; chest `Chest2`, `Chest`, `Spine1`, `Spine`; head `Head`; upper arm
//! `LeftArm`, `LeftShoulder` (in CMU files `LeftShoulder` is the upper arm and `LeftCollar`
//! the clavicle); forearm `LeftForeArm`, `LeftElbow`; hand `LeftHand`, `LeftWrist`; thigh
//! `LeftUpLeg`, `LeftHip`; shin `LeftLeg`, `LeftKnee`; foot `LeftFoot`, `LeftAnkle`; the
//! same for the right. A sensor rides in its joint's frame (the bone from that joint to the
//! next part's joint); truth joint `<part's joint name>` is the mapped joint's position.

use std::collections::BTreeMap;
use std::fmt;

use glam::{DQuat, DVec3};
use kokkaku_model::Part;

use crate::artefacts::Artefacts;
use crate::body::{Body, joint_name};
use crate::rng::Rng;
use crate::take::{Finish, Take, Tracks, finish, mount};

/// Metres per CMU unit.
pub const CMU_UNIT_M: f64 = 0.0564;

/// Reader limits, so that a hostile header cannot cause a huge allocation.
const MAX_JOINTS: usize = 1024;
const MAX_FRAMES: usize = 1_000_000;

/// A BVH channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

/// One joint of a BVH hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct BvhJoint {
    /// Name as the file gives it.
    pub name: String,
    /// Index of the parent joint; `None` for the root.
    pub parent: Option<usize>,
    /// Offset from the parent joint, file units, in the parent's frame.
    pub offset: DVec3,
    /// The joint's channels in file order.
    pub channels: Vec<Channel>,
    /// Index of the joint's first channel in a motion row.
    pub first_channel: usize,
    /// The `End Site` offset, if the joint has one.
    pub end_site: Option<DVec3>,
}

/// A parsed BVH file.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    /// The joints, parents before children.
    pub joints: Vec<BvhJoint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// One row of channel values per frame.
    pub frames: Vec<Vec<f64>>,
}

/// A BVH file that cannot be read, or a clip that cannot carry the sensors.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BvhError {
    /// 1-based line, 0 when not tied to a line.
    pub line: usize,
    /// What was expected.
    pub message: String,
}

impl fmt::Display for BvhError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line > 0 {
            write!(f, "line {}: {}", self.line, self.message)
        } else {
            f.write_str(&self.message)
        }
    }
}

impl std::error::Error for BvhError {}

/// Whitespace tokens with their line numbers.
struct Tokens<'a> {
    items: Vec<(usize, &'a str)>,
    pos: usize,
}

impl<'a> Tokens<'a> {
    fn new(text: &'a str) -> Self {
        let items = text
            .lines()
            .enumerate()
            .flat_map(|(i, l)| l.split_whitespace().map(move |t| (i + 1, t)))
            .collect();
        Tokens { items, pos: 0 }
    }

    fn line(&self) -> usize {
        self.items
            .get(self.pos.min(self.items.len().saturating_sub(1)))
            .map_or(0, |t| t.0)
    }

    fn err(&self, message: impl Into<String>) -> BvhError {
        BvhError {
            line: self.line(),
            message: message.into(),
        }
    }

    fn next(&mut self, what: &str) -> Result<&'a str, BvhError> {
        let t = self
            .items
            .get(self.pos)
            .map(|t| t.1)
            .ok_or_else(|| self.err(format!("file ends, expected {what}")))?;
        self.pos += 1;
        Ok(t)
    }

    fn expect(&mut self, word: &str) -> Result<(), BvhError> {
        let t = self.next(word)?;
        if t.eq_ignore_ascii_case(word) {
            Ok(())
        } else {
            self.pos -= 1;
            Err(self.err(format!("expected `{word}`, found `{t}`")))
        }
    }

    fn number(&mut self) -> Result<f64, BvhError> {
        let t = self.next("a number")?;
        match t.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => {
                self.pos -= 1;
                Err(self.err(format!("expected a number, found `{t}`")))
            }
        }
    }

    fn vec3(&mut self) -> Result<DVec3, BvhError> {
        Ok(DVec3::new(self.number()?, self.number()?, self.number()?))
    }
}

/// Parses a BVH file. Bad input is an error naming the line, never a panic.
pub fn parse(text: &str) -> Result<Bvh, BvhError> {
    let mut tk = Tokens::new(text);
    tk.expect("HIERARCHY")?;
    tk.expect("ROOT")?;
    let mut joints = Vec::new();
    let mut channels = 0usize;
    parse_joint(&mut tk, None, &mut joints, &mut channels, 0)?;
    tk.expect("MOTION")?;
    tk.expect("Frames:")?;
    let n = tk.number()?;
    if n < 0.0 || n.fract() != 0.0 || n > MAX_FRAMES as f64 {
        return Err(tk.err(format!("bad frame count {n}")));
    }
    let n = n as usize;
    tk.expect("Frame")?;
    tk.expect("Time:")?;
    let frame_time = tk.number()?;
    if frame_time <= 0.0 {
        return Err(tk.err("frame time must be positive"));
    }
    let mut frames = Vec::with_capacity(n.min(100_000));
    for _ in 0..n {
        let row = (0..channels)
            .map(|_| tk.number())
            .collect::<Result<Vec<_>, _>>()?;
        frames.push(row);
    }
    Ok(Bvh {
        joints,
        frame_time,
        frames,
    })
}

fn parse_joint(
    tk: &mut Tokens<'_>,
    parent: Option<usize>,
    joints: &mut Vec<BvhJoint>,
    channels: &mut usize,
    depth: usize,
) -> Result<(), BvhError> {
    if joints.len() >= MAX_JOINTS || depth > 256 {
        return Err(tk.err("too many joints"));
    }
    let name = tk.next("a joint name")?.to_owned();
    tk.expect("{")?;
    tk.expect("OFFSET")?;
    let offset = tk.vec3()?;
    tk.expect("CHANNELS")?;
    let count = tk.number()?;
    if !(0.0..=6.0).contains(&count) || count.fract() != 0.0 {
        return Err(tk.err(format!("bad channel count {count}")));
    }
    let mut chans = Vec::new();
    for _ in 0..count as usize {
        let c = match tk.next("a channel")?.to_ascii_lowercase().as_str() {
            "xposition" => Channel::Xposition,
            "yposition" => Channel::Yposition,
            "zposition" => Channel::Zposition,
            "xrotation" => Channel::Xrotation,
            "yrotation" => Channel::Yrotation,
            "zrotation" => Channel::Zrotation,
            other => return Err(tk.err(format!("unknown channel `{other}`"))),
        };
        chans.push(c);
    }
    let me = joints.len();
    joints.push(BvhJoint {
        name,
        parent,
        offset,
        channels: chans,
        first_channel: *channels,
        end_site: None,
    });
    *channels += count as usize;
    loop {
        let t = tk.next("`JOINT`, `End` or `}`")?;
        match t {
            "}" => return Ok(()),
            "JOINT" => parse_joint(tk, Some(me), joints, channels, depth + 1)?,
            "End" => {
                tk.expect("Site")?;
                tk.expect("{")?;
                tk.expect("OFFSET")?;
                let end = tk.vec3()?;
                tk.expect("}")?;
                joints[me].end_site = Some(end);
            }
            other => {
                tk.pos -= 1;
                return Err(tk.err(format!("expected `JOINT`, `End` or `}}`, found `{other}`")));
            }
        }
    }
}

impl Bvh {
    /// The index of the joint with this name.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// World rotation and position (file units) of every joint at `frame`; rotations compose
    /// in channel order (R = R₁·R₂·R₃, the BVH convention).
    pub fn pose(&self, frame: usize) -> Vec<(DQuat, DVec3)> {
        let row = self.frames.get(frame).map_or(&[][..], Vec::as_slice);
        let mut out: Vec<(DQuat, DVec3)> = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let mut rot = DQuat::IDENTITY;
            let mut trans = DVec3::ZERO;
            for (k, c) in j.channels.iter().enumerate() {
                let x = row.get(j.first_channel + k).copied().unwrap_or(0.0);
                match c {
                    Channel::Xposition => trans.x = x,
                    Channel::Yposition => trans.y = x,
                    Channel::Zposition => trans.z = x,
                    Channel::Xrotation => rot *= DQuat::from_rotation_x(x.to_radians()),
                    Channel::Yrotation => rot *= DQuat::from_rotation_y(x.to_radians()),
                    Channel::Zrotation => rot *= DQuat::from_rotation_z(x.to_radians()),
                }
            }
            let local = j.offset + trans;
            let world = match j.parent.and_then(|p| out.get(p)) {
                Some(&(pr, pp)) => ((pr * rot).normalize(), pp + pr * local),
                None => (rot.normalize(), local),
            };
            out.push(world);
        }
        out
    }

    /// The rest-pose position of joint `j` relative to joint `ancestor`, in file units.
    fn rest_from(&self, ancestor: usize, mut j: usize) -> DVec3 {
        let mut v = DVec3::ZERO;
        while j != ancestor {
            v += self.joints[j].offset;
            match self.joints[j].parent {
                Some(p) => j = p,
                None => break,
            }
        }
        v
    }
}

/// The BVH joint names a part may go by, first match wins.
pub fn joint_candidates(part: Part) -> &'static [&'static str] {
    match part {
        Part::Hips => &["Hips"],
        Part::Chest => &["Chest2", "Chest", "Spine1", "Spine"],
        Part::Head => &["Head"],
        Part::LeftUpperArm => &["LeftArm", "LeftShoulder"],
        Part::RightUpperArm => &["RightArm", "RightShoulder"],
        Part::LeftForearm => &["LeftForeArm", "LeftElbow"],
        Part::RightForearm => &["RightForeArm", "RightElbow"],
        Part::LeftHand => &["LeftHand", "LeftWrist"],
        Part::RightHand => &["RightHand", "RightWrist"],
        Part::LeftThigh => &["LeftUpLeg", "LeftHip"],
        Part::RightThigh => &["RightUpLeg", "RightHip"],
        Part::LeftShin => &["LeftLeg", "LeftKnee"],
        Part::RightShin => &["RightLeg", "RightKnee"],
        Part::LeftFoot => &["LeftFoot", "LeftAnkle"],
        Part::RightFoot => &["RightFoot", "RightAnkle"],
    }
}

/// The joint of every part, in [`Part::ALL`] order.
pub fn map_joints(bvh: &Bvh) -> Result<[usize; 15], BvhError> {
    let mut out = [0; 15];
    for part in Part::ALL {
        out[part.index()] = joint_candidates(part)
            .iter()
            .find_map(|n| bvh.find(n))
            .ok_or_else(|| BvhError {
                line: 0,
                message: format!(
                    "no joint for {part} (looked for {})",
                    joint_candidates(part).join(", ")
                ),
            })?;
    }
    Ok(out)
}

/// Virtual sensors on a CMU clip.
#[derive(Clone, Debug, PartialEq)]
pub struct CmuSpec {
    /// Clip name, the file stem in `fixtures/sources/cmu/` (`131_01`).
    pub clip: String,
    /// Seed of mountings, shuffling, names and artefacts.
    pub seed: u64,
    /// First source frame used.
    pub start: usize,
    /// Use every `step`-th source frame (4 turns the clips' 120 Hz into 30 Hz).
    pub step: usize,
    /// At most this many frames (fewer if the clip ends).
    pub frames: usize,
    /// The clip's nominal frame rate, Hz (CMU: 120); the file's frame time wins where it
    /// disagrees by more than 0.1 %.
    pub source_rate_hz: f64,
    /// Metres per file unit.
    pub unit_m: f64,
    /// Parts without a sensor.
    pub missing: Vec<Part>,
    /// Shuffle the sensor order.
    pub shuffle: bool,
    /// Channel-style names (`ch07`).
    pub anonymous: bool,
    /// Tracker artefacts.
    pub artefacts: Artefacts,
}

impl CmuSpec {
    /// 180 frames at 30 Hz (every 4th of the clip's 120 Hz) from source frame 200 of `clip`, 15 clean sensors in order.
    pub fn new(clip: &str, seed: u64) -> Self {
        CmuSpec {
            clip: clip.to_owned(),
            seed,
            start: 200,
            step: 4,
            frames: 180,
            source_rate_hz: 120.0,
            unit_m: CMU_UNIT_M,
            missing: Vec::new(),
            shuffle: false,
            anonymous: false,
            artefacts: Artefacts::none(),
        }
    }

    /// The take's frame rate, Hz.
    pub fn rate_hz(&self) -> f64 {
        self.source_rate_hz / self.step.max(1) as f64
    }
}

/// Straps virtual sensors to the clip's bones and samples them; truth from the same forward
/// kinematics. The transmitter stands 0.9 m above the floor, 1 m beside the middle of the
/// root's path.
pub fn generate(text: &str, spec: &CmuSpec) -> Result<Take, BvhError> {
    let bvh = parse(text)?;
    let map = map_joints(&bvh)?;
    let step = spec.step.max(1);
    let used: Vec<usize> = (spec.start..bvh.frames.len())
        .step_by(step)
        .take(spec.frames)
        .collect();
    if used.len() < 2 {
        return Err(BvhError {
            line: 0,
            message: format!(
                "clip has {} frames, none left from frame {}",
                bvh.frames.len(),
                spec.start
            ),
        });
    }
    // CMU writes 1/120 s as `.0083333`; take the nominal rate where the file agrees with it.
    let file_rate = 1.0 / (bvh.frame_time * step as f64);
    let rate_hz = if (file_rate / spec.rate_hz() - 1.0).abs() < 1e-3 {
        spec.rate_hz()
    } else {
        file_rate
    };
    let u = spec.unit_m;
    let poses: Vec<Vec<(DQuat, DVec3)>> = used
        .iter()
        .map(|&f| bvh.pose(f).into_iter().map(|(q, p)| (q, p * u)).collect())
        .collect();

    // Transmitter placement.
    let floor = poses
        .iter()
        .flat_map(|p| p.iter().map(|x| x.1.y))
        .fold(f64::INFINITY, f64::min);
    // Beside the middle of the root's path, 1 m off it to the performer's side, so the
    // performer stays within a tracker's range (about 2 m) for a few metres of walking.
    let root = map[Part::Hips.index()];
    let flat = |p: DVec3| DVec3::new(p.x, 0.0, p.z);
    let centre = poses.iter().map(|p| flat(p[root].1)).sum::<DVec3>() / poses.len() as f64;
    let travel = flat(poses[poses.len() - 1][root].1 - poses[0][root].1);
    let across = travel.cross(DVec3::Y).normalize_or(DVec3::X);
    let tx = centre + across * 1.0 + DVec3::new(0.0, floor + 0.9, 0.0);
    let root_rng = Rng::new(spec.seed);
    let parts: Vec<Part> = Part::ALL
        .into_iter()
        .filter(|p| !spec.missing.contains(p))
        .collect();
    let (positions, orientations, joints_local) = strap(
        &bvh,
        &map,
        &poses,
        &parts,
        tx,
        u,
        &mut root_rng.fork("mountings"),
    );
    let mut joints = BTreeMap::new();
    for part in Part::ALL {
        let j = map[part.index()];
        joints.insert(
            joint_name(part).to_owned(),
            poses.iter().map(|p| p[j].1 - tx).collect(),
        );
    }
    let mut info = BTreeMap::new();
    info.insert("source".to_owned(), format!("cmu {}", spec.clip));
    info.insert("seed".to_owned(), spec.seed.to_string());
    info.insert("rate_hz".to_owned(), format!("{rate_hz}"));
    info.insert("frames".to_owned(), used.len().to_string());
    info.insert(
        "source_frames".to_owned(),
        format!("{}..{} step {step}", used[0], used[used.len() - 1] + 1),
    );
    Ok(finish(
        Tracks {
            parts,
            positions,
            orientations,
            joints_local,
            joints,
            floor_y: floor - tx.y,
            rate_hz,
        },
        &Finish {
            shuffle: spec.shuffle,
            anonymous: spec.anonymous,
            artefacts: &spec.artefacts,
        },
        &root_rng,
        info,
    ))
}

/// Per-sensor clean tracks: positions, orientations, and the segment joints that stay fixed
/// in the sensor's frame.
type Strapped = (
    Vec<Vec<DVec3>>,
    Vec<Vec<DQuat>>,
    Vec<BTreeMap<String, DVec3>>,
);

/// Straps a sensor to each part's bone and samples it over the poses (metres), relative to
/// the transmitter at `tx`; `u` is metres per file unit.
fn strap(
    bvh: &Bvh,
    map: &[usize; 15],
    poses: &[Vec<(DQuat, DVec3)>],
    parts: &[Part],
    tx: DVec3,
    u: f64,
    rng: &mut Rng,
) -> Strapped {
    let radii = Body::new(1.7);
    let mut positions = Vec::new();
    let mut orientations = Vec::new();
    let mut joints_local = Vec::new();
    for &part in parts {
        let j = map[part.index()];
        // The bone runs to the next part's joint, or to the end site for head, hand and foot.
        let child = Part::ALL
            .into_iter()
            .find(|c| c.full_parent() == Some(part))
            .map(|c| map[c.index()]);
        let end = match child {
            Some(c) => bvh.rest_from(j, c),
            None => deepest_end(bvh, j),
        } * u;
        let m = mount(part, end, radii.segment(part).radius, rng);
        positions.push(
            poses
                .iter()
                .map(|p| p[j].1 + p[j].0 * m.offset - tx)
                .collect::<Vec<_>>(),
        );
        orientations.push(
            poses
                .iter()
                .map(|p| (p[j].0 * m.rotation).normalize())
                .collect::<Vec<_>>(),
        );
        // The joints of this bone that stay fixed in the sensor's frame (within 1 mm).
        let mut local = BTreeMap::new();
        let mut candidates = vec![part];
        candidates.extend(
            Part::ALL
                .into_iter()
                .filter(|c| c.full_parent() == Some(part)),
        );
        for c in candidates {
            let jc = map[c.index()];
            let pts: Vec<DVec3> = poses
                .iter()
                .map(|p| m.rotation.inverse() * (p[j].0.inverse() * (p[jc].1 - p[j].1) - m.offset))
                .collect();
            let first = pts[0];
            if pts.iter().all(|x| (*x - first).length() < 1e-3) {
                local.insert(joint_name(c).to_owned(), first);
            }
        }
        joints_local.push(local);
    }
    (positions, orientations, joints_local)
}

/// The rest-pose end of a terminal bone: down the first-child chain to an end site.
fn deepest_end(bvh: &Bvh, j: usize) -> DVec3 {
    let mut cur = j;
    for _ in 0..bvh.joints.len() {
        let child = bvh.joints.iter().position(|x| x.parent == Some(cur));
        match child {
            Some(c) if bvh.rest_from(j, c).length() > 0.0 || bvh.joints[c].end_site.is_some() => {
                let here = bvh.rest_from(j, c);
                if let Some(e) = bvh.joints[c].end_site {
                    return here + e;
                }
                cur = c;
            }
            Some(c) => cur = c,
            None => {
                return bvh.rest_from(j, cur) + bvh.joints[cur].end_site.unwrap_or(DVec3::ZERO);
            }
        }
    }
    bvh.rest_from(j, cur)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TINY: &str = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition \
        Zposition Zrotation Yrotation Xrotation\n JOINT Chest\n {\n  OFFSET 0 2 0\n  CHANNELS 3 \
        Zrotation Yrotation Xrotation\n  End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\nMOTION\n\
        Frames: 2\nFrame Time: 0.5\n1 2 3 0 0 0 0 0 0\n1 2 3 90 0 0 0 0 0\n";

    #[test]
    fn parses_hierarchy_and_motion_and_runs_forward_kinematics() {
        let b = parse(TINY).unwrap();
        assert_eq!(b.joints.len(), 2);
        assert_eq!(b.joints[1].parent, Some(0));
        assert_eq!(b.joints[1].end_site, Some(DVec3::new(0.0, 1.0, 0.0)));
        assert_eq!(b.frames.len(), 2);
        let p0 = b.pose(0);
        assert!((p0[1].1 - DVec3::new(1.0, 4.0, 3.0)).length() < 1e-12);
        // Root turned 90° about z: the chest offset (0, 2, 0) goes to (−2, 0, 0).
        let p1 = b.pose(1);
        assert!((p1[1].1 - DVec3::new(-1.0, 2.0, 3.0)).length() < 1e-12);
    }

    #[test]
    fn bad_input_is_an_error_with_a_line_never_a_panic() {
        for bad in [
            "",
            "HIERARCHY",
            "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0\n",
            &TINY.replace("Frames: 2", "Frames: 3"),
            &TINY.replace("CHANNELS 3", "CHANNELS 9"),
            &TINY.replace("Xrotation\n  End", "Wrotation\n  End"),
            &TINY.replace("Frame Time: 0.5", "Frame Time: -1"),
            &TINY.replace("1 2 3 90", "1 2 x 90"),
        ] {
            assert!(parse(bad).is_err(), "{bad:?}");
        }
        let e = parse(&TINY.replace("1 2 3 90", "1 2 x 90")).unwrap_err();
        assert_eq!(e.line, 20, "{e}");
    }

    #[test]
    fn every_truncation_of_a_file_fails_cleanly() {
        for i in 0..TINY.len() {
            if TINY.is_char_boundary(i) {
                let _ = parse(&TINY[..i]);
            }
        }
    }
}
