//! The BVH writer (`shared/spec/cli.md`, output layout `bvh`).
//!
//! - Joints are named by part; `hips` is the root with 6 channels (`Xposition Yposition
//!   Zposition Zrotation Xrotation Yrotation`), every other joint has 3 (`Zrotation Xrotation
//!   Yrotation`: R = Rz·Rx·Ry). Missing parts are absent; a part hangs off its nearest
//!   present ancestor ([`MissingParts::Absent`], the default). Head, hands and feet end in an
//!   `End Site`.
//! - With [`MissingParts::Virtual`] (`--bvh-missing virtual`) a segment without a sensor is a
//!   joint named by its part (a missing forearm: `left_forearm`, at the elbow) between the
//!   parent and the child: its OFFSET is the two-point fit's proximal point on the parent
//!   (fixed in the parent's sensor frame), its rotation a swing only, relative to the parent,
//!   that turns its rest direction to point at the child's own joint on the child's sensor
//!   ([`Skeleton::virtual_direction`]), and the child hangs off it at the fit's constant
//!   length, its rotation local to the virtual joint's. Forward kinematics is then
//!   [`Skeleton::world_joints_with`]. Positions-only takes keep missing parts absent (no
//!   sensor frame holds the point).
//! - The root's OFFSET is `0 0 0`; its position channels carry the absolute hips joint
//!   position (tools disagree on whether a root offset adds to them).
//! - y up (the labelled up turned to `+y`), right-handed, centimetres by default.
//! - Rest pose: the pose at the reference frame (the first frame where every skeleton sensor
//!   is valid). A segment's world rotation is its sensor's orientation times a constant rest
//!   alignment (the inverse of that orientation at the reference frame), so every rotation is
//!   the identity there and the OFFSETs are the bones as they lay in that frame. A joint's
//!   local rotation is its parent segment's world rotation⁻¹ · its own.
//! - OFFSETs come from the estimated joint centres, constant bones by construction, so the
//!   written file's forward kinematics reproduces [`Skeleton::world_joints`] exactly (up to
//!   the printed digits).
//! - Positions-only takes: rotations are derived from the bone directions — swing only
//!   (shortest arc) for a segment with one child, a two-vector frame (first child, and the
//!   left-minus-right pair of the others) for hips and chest; offsets are the bones at the
//!   reference frame, so joints follow the sensors' directions at constant bone lengths.
//! - One BVH frame per input frame; `Frame Time` from the input's rate (1/30 s when the file
//!   has none, with a warning from the caller); dropouts hold the last valid sample.

use std::fmt::Write as _;

use glam::{DQuat, DVec3};
use kokkaku_model::{MissingParts, Part, Recording, SensorPose, SignedAxis, Skeleton};

use crate::motion::{BLOCK, Lanes, MotionText, PoseStream, fmt_num, mul4, normalize4};

/// Length unit of a BVH file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BvhUnit {
    /// Centimetres (the default: what most tools assume).
    #[default]
    Centimetres,
    /// Metres.
    Metres,
    /// Inches.
    Inches,
}

impl BvhUnit {
    /// File units per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            BvhUnit::Centimetres => 100.0,
            BvhUnit::Metres => 1.0,
            BvhUnit::Inches => 1.0 / 0.0254,
        }
    }
}

/// How to write a BVH file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BvhOptions {
    /// Length unit.
    pub unit: BvhUnit,
    /// The recording's axis that labelling took as up; turned to `+y`.
    pub up: SignedAxis,
    /// Missing segments absent (the default) or written as virtual joints.
    pub missing: MissingParts,
}

/// The frame time written when the recording has no rate.
pub const DEFAULT_FRAME_TIME: f64 = 1.0 / 30.0;

/// Decimals of OFFSETs and positions (file units) and of angles (degrees): 1e-6 cm and
/// 1e-6° keep the written skeleton within a micrometre of the estimate. The motion section's
/// numbers are written by [`MotionText::line6`], which has this fixed.
const DECIMALS: usize = 6;

/// The joints of a skeleton in BVH order (depth first, children in [`Part::ALL`] order),
/// missing parts absent.
pub fn joint_order(skeleton: &Skeleton) -> Vec<Part> {
    joint_order_with(skeleton, MissingParts::Absent)
}

/// [`joint_order`] with missing segments as `missing` says (virtual joints included).
pub fn joint_order_with(skeleton: &Skeleton, missing: MissingParts) -> Vec<Part> {
    fn visit(tree: &[(Part, Option<Part>)], p: Part, out: &mut Vec<Part>) {
        out.push(p);
        for &(c, _) in tree.iter().filter(|(_, q)| *q == Some(p)) {
            visit(tree, c, out);
        }
    }
    let tree = skeleton.tree(missing);
    let mut out = Vec::with_capacity(tree.len());
    visit(&tree, Part::Hips, &mut out);
    out
}

/// The first frame where every skeleton sensor is valid (0 if none is).
fn reference_frame(recording: &Recording, skeleton: &Skeleton) -> usize {
    let sensors: Vec<usize> = skeleton
        .parts()
        .into_iter()
        .filter_map(|p| skeleton.sensor_of(p))
        .collect();
    (0..recording.frame_count())
        .find(|&t| sensors.iter().all(|&s| recording.sensors[s].valid[t]))
        .unwrap_or(0)
}

/// Writes the BVH text of a labelled take: `recording` as cleaned for the labelling (see
/// `kokkaku_engine::cleaned_recording`), its estimated `skeleton`.
pub fn write_bvh(recording: &Recording, skeleton: &Skeleton, opts: &BvhOptions) -> String {
    let bytes = write_bvh_bytes(recording, skeleton, opts);
    // Valid UTF-8 by construction (ASCII numbers after a UTF-8 header); the lossy arm is
    // never taken.
    String::from_utf8(bytes).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// [`write_bvh`] as bytes, for a caller that writes them to a file: the text is ASCII after a
/// UTF-8 header, and checking megabytes of it again only to make a `String` is wasted work.
pub fn write_bvh_bytes(recording: &Recording, skeleton: &Skeleton, opts: &BvhOptions) -> Vec<u8> {
    let mut poses = PoseStream::new(recording, opts.up);
    let t_ref = reference_frame(recording, skeleton);
    let scale = opts.unit.per_metre();
    let tree = skeleton.tree(opts.missing);
    let order = joint_order_with(skeleton, opts.missing);
    let mut rig = if skeleton.positions_only {
        positions_only_rig(skeleton, &poses, t_ref)
    } else {
        oriented_rig(skeleton, &poses, t_ref, opts.missing)
    };
    // Each joint's parent, looked up once rather than per frame.
    let parents: Vec<Option<usize>> = order
        .iter()
        .map(|&p| {
            tree.iter()
                .find(|(q, _)| *q == p)
                .and_then(|(_, parent)| parent.map(Part::index))
        })
        .collect();

    let mut head = String::with_capacity(4096);
    head.push_str("HIERARCHY\n");
    write_joint(
        &mut head,
        &tree,
        Part::Hips,
        0,
        &rig.offsets,
        &rig.ends,
        scale,
    );
    let frame_time = recording
        .frame_rate
        .filter(|r| r.is_finite() && *r > 0.0)
        .map_or(DEFAULT_FRAME_TIME, |r| 1.0 / r);
    let frames = poses.frames();
    let _ = writeln!(head, "MOTION\nFrames: {frames}");
    let _ = writeln!(head, "Frame Time: {}", fmt_num(frame_time, 8));

    // The motion section as bytes (every number is ASCII), about ten bytes a channel: one
    // allocation for the whole file.
    let channels = 3 + 3 * order.len();
    let mut out = MotionText::new(head.into_bytes(), frames * channels * 11);
    // Each joint's segment and its parent's, the order of the channels.
    let joints: Vec<(usize, Option<usize>)> = order
        .iter()
        .zip(&parents)
        .map(|(p, parent)| (p.index(), *parent))
        .collect();
    // One frame's channels, written as one line (its first `channels` numbers).
    let mut line = [0.0; 3 + 3 * 15];
    let mut block = Box::new(Block::new(recording.sensors.len()));
    let mut angles = Channels::new();
    let mut unwrapped = Box::new([[0.0; BLOCK]; 45]);
    let mut t0 = 0;
    while t0 < frames {
        // A block of frames a stage at a time (the segments' rotations, the joints' local
        // rotations and fast angles, their unwrapping), then frame by frame the text.
        let n = BLOCK.min(frames - t0);
        rig.motion
            .fill(&mut poses, t0, n, skeleton, scale, &mut block);
        block.local_angles(&joints);
        angles.block(joints.len(), &block, n, &mut unwrapped);
        for i in 0..n {
            line[..3].copy_from_slice(&[block.root.x[i], block.root.y[i], block.root.z[i]]);
            for (slot, channel) in line[3..channels].iter_mut().zip(unwrapped.iter()) {
                *slot = channel[i];
            }
            out.line6(&line[..channels]);
        }
        for k in 0..joints.len() {
            block.carry[k] = block.local[k].get(n - 1);
        }
        t0 += n;
    }
    out.into_bytes()
}

/// The stages' arrays for one block of [`BLOCK`] frames.
struct Block {
    /// Each segment's world rotation ([`Part::index`]); the identity for a part that has none.
    world: [Lanes; 15],
    /// The root joint's position (file units), `w` unused.
    root: Lanes,
    /// Each joint's local rotation ([`joint_order`] order), normalised.
    local: [Lanes; 15],
    /// Each joint's local rotation at the frame before the block.
    carry: [DQuat; 15],
    /// Each channel's fast angle (joint `k`'s `Zrotation Xrotation Yrotation` at `3k..3k + 3`),
    /// not unwrapped.
    angles: [[f64; BLOCK]; 45],
    /// Which sample of each sensor every frame of the block reads, and each sensor's last
    /// valid frame before the block (see [`PoseStream::picks`]).
    picks: Vec<[usize; BLOCK]>,
    last: Vec<Option<usize>>,
}

impl Block {
    /// A block for a take of `sensors` sensors.
    fn new(sensors: usize) -> Self {
        Block {
            world: [Lanes::IDENTITY; 15],
            root: Lanes::IDENTITY,
            local: [Lanes::IDENTITY; 15],
            carry: [DQuat::IDENTITY; 15],
            angles: [[0.0; BLOCK]; 45],
            picks: vec![[0; BLOCK]; sensors],
            last: vec![None; sensors],
        }
    }

    /// The joints' local rotations, `W_parent⁻¹ · W` normalised (the root's `W` normalised),
    /// and their fast ZXY angles, over the block. Every lane is computed, the ones past the
    /// take's last frame too (they hold earlier frames' or the identity's numbers, and are
    /// not written): loops of a constant count over whole arrays have no bounds checks, and
    /// vectorise.
    fn local_angles(&mut self, joints: &[(usize, Option<usize>)]) {
        for (k, &(seg, parent)) in joints.iter().enumerate() {
            let w = &self.world[seg];
            let l = &mut self.local[k];
            match parent {
                None => {
                    for i in 0..BLOCK {
                        (l.x[i], l.y[i], l.z[i], l.w[i]) =
                            normalize4(w.x[i], w.y[i], w.z[i], w.w[i]);
                    }
                }
                Some(p) => {
                    let pw = &self.world[p];
                    for i in 0..BLOCK {
                        // `inverse()` of a unit quaternion is glam's conjugate.
                        let q = mul4(
                            (-pw.x[i], -pw.y[i], -pw.z[i], pw.w[i]),
                            (w.x[i], w.y[i], w.z[i], w.w[i]),
                        );
                        (l.x[i], l.y[i], l.z[i], l.w[i]) = normalize4(q.0, q.1, q.2, q.3);
                    }
                }
            }
            let Some(out) = self.angles.get_mut(3 * k..3 * k + 3) else {
                continue;
            };
            zxy_deg_lanes(l, out);
        }
    }
}

/// [`zxy_deg_by`] with [`atan2_fast`] over a block's lanes into `out` (`Zrotation`,
/// `Xrotation`, `Yrotation`), to the bit, in stages: the matrix elements and the `atan2`
/// arguments first, then each `atan2` over all lanes. One loop doing it all is, to the
/// compiler, too big to vectorise; these are not. Branch-free: the gimbal-lock case (`cy`
/// not above `16ε`, NaN included, as `zxy_deg_by` branches) picks its first `atan2`'s
/// arguments and a zero third angle by selects. Lane for lane the same operations, so the
/// same bits (a test holds them equal; a NaN stays a NaN, whichever one, and is never
/// printed from here: it fails every check of [`Channels`]).
fn zxy_deg_lanes(q: &Lanes, out: &mut [[f64; BLOCK]]) {
    let [az, ax, ay] = out else {
        return;
    };
    let mut args = [[0.0; BLOCK]; 6];
    let mut free = [false; BLOCK];
    for i in 0..BLOCK {
        let (c0x, c0y, c0z, c1x, c1y, c1z, c2z) = zxy_elements(q.x[i], q.y[i], q.z[i], q.w[i]);
        let cy = (c2z * c2z + c0z * c0z).sqrt();
        let f = cy > 16.0 * f64::EPSILON;
        args[0][i] = if f { c1x } else { -c0y };
        args[1][i] = if f { c1y } else { c0x };
        args[2][i] = -c1z;
        args[3][i] = cy;
        args[4][i] = c0z;
        args[5][i] = c2z;
        free[i] = f;
    }
    for i in 0..BLOCK {
        az[i] = (-atan2_fast(args[0][i], args[1][i])).to_degrees();
    }
    for i in 0..BLOCK {
        ax[i] = (-atan2_fast(args[2][i], args[3][i])).to_degrees();
    }
    for i in 0..BLOCK {
        let c = atan2_fast(args[4][i], args[5][i]);
        ay[i] = (-(if free[i] { c } else { 0.0 })).to_degrees();
    }
}

/// `EulerOrder::Zxy.angles_deg(q)` to the bit, for the one order BVH writes: glam's
/// `DQuat::to_euler(ZXY)` builds the whole rotation matrix and picks its elements by an
/// order chosen at run time; this builds only the five elements the order reads, with the
/// same expressions, and the same `atan2`s (tested equal on random and gimbal-locked
/// rotations).
fn zxy_deg(q: DQuat) -> (f64, f64, f64) {
    zxy_deg_by(q, f64::atan2)
}

/// [`zxy_deg`] with `atan2(y, x)` given: libm's, or [`atan2_fast`].
#[inline]
fn zxy_deg_by(q: DQuat, atan2: impl Fn(f64, f64) -> f64) -> (f64, f64, f64) {
    // DMat3::from_quat, the elements used: c0 = column 0 and so on.
    let x2 = q.x + q.x;
    let y2 = q.y + q.y;
    let z2 = q.z + q.z;
    let xx = q.x * x2;
    let xy = q.x * y2;
    let xz = q.x * z2;
    let yy = q.y * y2;
    let yz = q.y * z2;
    let zz = q.z * z2;
    let wx = q.w * x2;
    let wy = q.w * y2;
    let wz = q.w * z2;
    let c0x = 1.0 - (yy + zz);
    let c0y = xy + wz;
    let c0z = xz - wy;
    let c1x = xy - wz;
    let c1y = 1.0 - (xx + zz);
    let c1z = yz + wx;
    let c2z = 1.0 - (xx + yy);
    // glam's Shoemake extraction for ZXY (i = z, j = x, k = y; even parity, so negated).
    let cy = (c2z * c2z + c0z * c0z).sqrt();
    let (a, b, c) = if cy > 16.0 * f64::EPSILON {
        (atan2(c1x, c1y), atan2(-c1z, cy), atan2(c0z, c2z))
    } else {
        (atan2(-c0y, c0x), atan2(-c1z, cy), 0.0)
    };
    ((-a).to_degrees(), (-b).to_degrees(), (-c).to_degrees())
}

/// The rotation matrix elements [`zxy_deg_by`] reads (`c0x, c0y, c0z, c1x, c1y, c1z, c2z`),
/// by its expressions.
#[inline]
fn zxy_elements(qx: f64, qy: f64, qz: f64, qw: f64) -> (f64, f64, f64, f64, f64, f64, f64) {
    let x2 = qx + qx;
    let y2 = qy + qy;
    let z2 = qz + qz;
    let xx = qx * x2;
    let xy = qx * y2;
    let xz = qx * z2;
    let yy = qy * y2;
    let yz = qy * z2;
    let zz = qz * z2;
    let wx = qw * x2;
    let wy = qw * y2;
    let wz = qw * z2;
    (
        1.0 - (yy + zz),
        xy + wz,
        xz - wy,
        xy - wz,
        1.0 - (xx + zz),
        yz + wx,
        1.0 - (xx + yy),
    )
}

/// `atan2(y, x)` within 1e-15 of libm's (tested to be within 2e-15 rad on millions of
/// arguments): a third of libm's instructions, none of its special-case paths. NaN when
/// both arguments are zero, both infinite or either NaN (`0/0`, `∞/∞` and NaN propagate;
/// the caller then asks libm); one infinite argument gives libm's angle.
///
/// Octant reduction to `u` in [−tan π/8, tan π/8] (`atan t = π/4 + atan((t−1)/(t+1))`), then
/// `atan u = u + u·s·R(s)`, `s = u²`, with `R` a degree-10 Chebyshev fit (mpmath
/// `chebyfit`, error 2e-18 on the interval, below the rounding of the result).
#[inline]
fn atan2_fast(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    const R: [f64; 11] = [
        -0.333_333_333_333_333_3,
        0.199_999_999_999_955_2,
        -0.142_857_142_846_665_42,
        0.111_111_110_152_563_61,
        -0.090_909_045_781_239_03,
        0.076_921_831_908_260_87,
        -0.066_645_114_473_819_48,
        0.058_581_489_128_022_1,
        -0.050_854_497_379_402_6,
        0.039_231_658_295_587_19,
        -0.019_176_887_119_062_26,
    ];
    let ax = x.abs();
    let ay = y.abs();
    let swap = ay > ax;
    // Selects, not branches (each operand is cheap and safe to compute): the writer runs this
    // over a block's lanes, and a branch there would stop the vectorisation.
    let num = if swap { ax } else { ay };
    let den = if swap { ay } else { ax };
    let far = num > TAN_PI_8 * den;
    let n = if far { num - den } else { num };
    let d = if far { num + den } else { den };
    let base = if far { FRAC_PI_4 } else { 0.0 };
    let u = n / d;
    let s = u * u;
    // Estrin's scheme: the powers and the pairs are independent, so the chain of dependent
    // operations is four deep instead of Horner's ten.
    let s2 = s * s;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let p01 = R[0] + R[1] * s;
    let p23 = R[2] + R[3] * s;
    let p45 = R[4] + R[5] * s;
    let p67 = R[6] + R[7] * s;
    let p89 = R[8] + R[9] * s;
    let p = (p01 + p23 * s2) + (p45 + p67 * s2) * s4 + (p89 + R[10] * s2) * s8;
    let r = base + (u + u * s * p);
    let r = if swap { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    r.copysign(y)
}

/// The ZXY channels of every joint, frame after frame, unwrapped, as [`zxy_deg`] and
/// [`unwrap_deg`] give them, but from angles computed with [`atan2_fast`] (libm's `atan2` was
/// a fifth of the writer): a fast angle differs from libm's by under 1e-12°, so it prints the
/// same six decimals unless it lies within that of a rounding boundary, and unwraps by the
/// same turns unless the turn is within that of a half. Both are checked with a wide margin
/// (1e-10°, a few hundredths of a percent of the values); a joint failing either check is
/// recomputed with libm, from its previous frame's rotation and turns, so the text is libm's
/// byte for byte.
struct Channels {
    /// Each channel's value at the previous frame.
    slots: [f64; 45],
    /// Whole turns added to each channel at the previous frame (none at the first).
    turns: [f64; 45],
    /// Frames done.
    t: usize,
    /// Joint blocks done by [`run`] and frame by frame, for the tests to see both.
    #[cfg(test)]
    paths: [usize; 2],
}

impl Channels {
    fn new() -> Self {
        Channels {
            slots: [0.0; 45],
            turns: [0.0; 45],
            t: 0,
            #[cfg(test)]
            paths: [0; 2],
        }
    }

    /// The channels of the first `joints` joints at the block's first `n` frames into `out`
    /// (`out[c][i]`: channel `c`, three a joint, at frame `i` of the block), from its fast
    /// angles and local rotations.
    ///
    /// A joint whose channels all keep their turns through the block and print surely is
    /// done a channel at a time over the whole block ([`run`], vectorised): the usual case.
    /// Any other joint (and every joint in the take's first block) goes frame by frame
    /// through [`Channels::joint`], the exact path where needed.
    #[expect(
        clippy::needless_range_loop,
        reason = "frame `i` indexes the angles, the rotations and the output alike"
    )]
    fn block(&mut self, joints: usize, block: &Block, n: usize, out: &mut [[f64; BLOCK]; 45]) {
        for k in 0..joints {
            let mut sure = self.t > 0;
            let mut last_turns = [0.0; 3];
            for (c, last) in last_turns.iter_mut().enumerate() {
                if sure {
                    let ch = 3 * k + c;
                    let (ok, turn) = run(
                        self.slots[ch],
                        self.turns[ch],
                        &block.angles[ch],
                        n,
                        &mut out[ch],
                    );
                    sure &= ok;
                    *last = turn;
                }
            }
            #[cfg(test)]
            {
                self.paths[usize::from(!sure)] += 1;
            }
            if sure {
                for (c, turn) in last_turns.into_iter().enumerate() {
                    self.slots[3 * k + c] = out[3 * k + c][n - 1];
                    self.turns[3 * k + c] = turn;
                }
                continue;
            }
            for i in 0..n {
                let fast = [0, 1, 2].map(|c| block.angles[3 * k + c][i]);
                let prev = if i > 0 {
                    block.local[k].get(i - 1)
                } else {
                    block.carry[k]
                };
                let values = self.joint(k, self.t + i, fast, block.local[k].get(i), prev);
                for (c, v) in values.into_iter().enumerate() {
                    out[3 * k + c][i] = v;
                }
            }
        }
        self.t += n;
    }

    /// Joint `k`'s channels at frame `t` from its fast angles `fast` and local rotation `q`
    /// (`prev` at the frame before), the previous frame's in [`slots`](Self::slots).
    fn joint(&mut self, k: usize, t: usize, fast: [f64; 3], q: DQuat, prev: DQuat) -> [f64; 3] {
        let mut values = fast;
        let mut turns = [0.0; 3];
        let mut sure = true;
        if t > 0 {
            for c in 0..3 {
                let h = (self.slots[3 * k + c] - values[c]) / 360.0;
                turns[c] = round_half_away(h);
                // NaN (a failed fast angle) fails every comparison, so it is never sure.
                sure &= 0.5 - (h - turns[c]).abs() > 1e-9 + h.abs() * TOL_REL;
                values[c] += 360.0 * turns[c];
            }
        }
        for v in values {
            sure &= prints_surely(v);
        }
        if !sure {
            (values, turns) = self.exact(k, t, q, prev);
        }
        self.slots[3 * k..3 * k + 3].copy_from_slice(&values);
        self.turns[3 * k..3 * k + 3].copy_from_slice(&turns);
        values
    }

    /// What [`zxy_deg`] and [`unwrap_deg`] give for joint `k` at rotation `q` at frame `t`,
    /// with the previous frame's channels recomputed the same way from its rotation `prev` and
    /// turns.
    #[cold]
    fn exact(&self, k: usize, t: usize, q: DQuat, prev: DQuat) -> ([f64; 3], [f64; 3]) {
        let (z, x, y) = zxy_deg(q);
        let now = [z, x, y];
        if t == 0 {
            return (now, [0.0; 3]);
        }
        let (pz, px, py) = zxy_deg(prev);
        let mut values = [0.0; 3];
        let mut turns = [0.0; 3];
        for (c, p) in [pz, px, py].into_iter().enumerate() {
            // The first frame is written as it is; later ones had their turns added.
            let prev = if t == 1 {
                p
            } else {
                p + 360.0 * self.turns[3 * k + c]
            };
            turns[c] = round_half_away((prev - now[c]) / 360.0);
            values[c] = unwrap_deg(now[c], prev, true);
        }
        (values, turns)
    }
}

/// One channel through a block's first `n` frames, as [`Channels::joint`] would take it on
/// its fast path frame after frame, into `out`, if that path is sure at every frame with the
/// turn `turn` it had at the frame before the block (whose value was `slot`): then returns
/// true and the turn to carry to the next block.
///
/// Why this is the frame-by-frame result to the bit. With `w = v + 360·turn` for every fast
/// angle `v` of the block, and `h` computed from the previous frame's `w` (or `slot`) as the
/// frame-by-frame path does, the check `0.5 − |h − turn| > 1e-9 + |h|·TOL_REL` is that
/// path's own turn check, and it puts `h` within a half of the integer `turn`, so that path
/// rounds `h` to `turn` — up to the sign of a zero turn: it rounds to a zero of `h`'s sign,
/// which changes no sum with a nonzero `v`, and with a zero `v` is checked to be `turn`'s
/// sign (a nonzero `turn` has `h`'s sign anyway). So it writes `w`, and by induction every
/// frame's `h` is the one computed here; `prints_surely(w)` is its other check. The turn
/// carried on is that path's rounding of the last `h`. Every lane is computed (a constant
/// count vectorises).
fn run(slot: f64, turn: f64, v: &[f64; BLOCK], n: usize, out: &mut [f64; BLOCK]) -> (bool, f64) {
    // Lanes past `n` (the take's last block) repeat the last frame, which then checks what
    // that frame checks, or fails: the joint goes frame by frame, as it may any time. A
    // mask of the lanes instead cost more than the checks (no 64-bit compare in SSE2).
    let mut v = *v;
    let last = n.clamp(1, BLOCK) - 1;
    let pad = v[last];
    v[last + 1..].fill(pad);
    for i in 0..BLOCK {
        out[i] = v[i] + 360.0 * turn;
    }
    let mut prev = [slot; BLOCK];
    prev[1..].copy_from_slice(&out[..BLOCK - 1]);
    let mut sure = true;
    for i in 0..BLOCK {
        let h = (prev[i] - v[i]) / 360.0;
        let ok = (0.5 - (h - turn).abs() > 1e-9 + h.abs() * TOL_REL)
            & prints_surely(out[i])
            & ((v[i] != 0.0) | (h.is_sign_negative() == turn.is_sign_negative()));
        sure &= ok;
    }
    (sure, round_half_away((prev[last] - v[last]) / 360.0))
}

/// Relative part of the margins of [`Channels`]: far above the rounding of the values and
/// their unwrapping (2⁻⁵² relative).
const TOL_REL: f64 = 1.0 / 1_099_511_627_776.0;

/// Whether every number within 1e-10 (plus `TOL_REL` relative) of `v` prints the same six
/// decimals as `v`: `v·10⁶` is further than that from a half (in millionths).
fn prints_surely(v: f64) -> bool {
    /// 2⁵²: below it, `d + 2⁵² − 2⁵²` is `d` rounded to an integer.
    const ROUND: f64 = 4_503_599_627_370_496.0;
    let d = v.abs() * 1e6;
    let r = (d + ROUND) - ROUND;
    // Up to 2⁵¹ the rounding trick is exact (NaN fails the comparison); without a branch, as
    // `Channels::frame` runs this over every channel.
    (d < 2_251_799_813_685_248.0) & ((d - r).abs() < 0.5 - (1e-4 + d * TOL_REL))
}

/// `a` shifted by whole turns to lie within 180° of `prev`.
fn unwrap_deg(a: f64, prev: f64, has_prev: bool) -> f64 {
    if !has_prev {
        return a;
    }
    a + 360.0 * round_half_away((prev - a) / 360.0)
}

/// `v.round()` to the bit (half away from zero, the sign of a zero kept; a NaN stays a NaN,
/// whatever its payload becomes, and prints as NaN either way) without the library
/// call `f64::round` is on a target without SSE4.1, and without a branch, so that a loop of
/// it vectorises. Below 2⁵², `|v| + 2⁵² − 2⁵²` is `|v|` rounded to an integer (ties to even),
/// one less than that where it rounded up is `|v|` truncated, and the remainder `|v| − trunc`
/// is exact, so comparing it with one half rounds half away; every step is exact. From 2⁵² on
/// `v` is already an integer (or infinite, or NaN) and is its own rounding.
#[inline]
fn round_half_away(v: f64) -> f64 {
    const BIG: f64 = 4_503_599_627_370_496.0;
    let a = v.abs();
    let r = (a + BIG) - BIG;
    let t = if r > a { r - 1.0 } else { r };
    let up = if a - t >= 0.5 { t + 1.0 } else { t };
    if a < BIG { up.copysign(v) } else { v }
}

/// What the motion section is drawn from: offsets (in the parent segment's rest frame,
/// metres), end sites, and how the segments' world rotations follow the sensors.
struct Rig<'a> {
    offsets: [DVec3; 15],
    ends: [Option<DVec3>; 15],
    motion: Motion<'a>,
}

/// How a rig's segments turn, frame by frame.
enum Motion<'a> {
    /// 6-DOF: a segment's world rotation is its sensor's orientation times the constant rest
    /// alignment; virtual joints swing towards the child's joint.
    Oriented {
        /// (segment, sensor, rest alignment) of every present part.
        segments: Vec<(usize, usize, DQuat)>,
        virtuals: Vec<VirtualSegment<'a>>,
        /// The sensors whose samples a frame reads (segments, root, virtual joints' ends).
        sensors: Vec<usize>,
    },
    /// Positions only: the segments' world rotations at a frame from every sensor's pose
    /// there (indexed by [`Part::index`], written into the array handed in).
    PerFrame(Box<SegmentRotations<'a>>),
}

/// Fills the segments' world rotations at a frame.
type SegmentRotations<'a> = dyn FnMut(&[SensorPose], &mut [DQuat; 15]) + 'a;

impl Motion<'_> {
    /// The segments' world rotations and the root joint's position (file units) at frames
    /// `t0..t0 + n` into `block`.
    fn fill(
        &mut self,
        poses: &mut PoseStream<'_>,
        t0: usize,
        n: usize,
        skeleton: &Skeleton,
        scale: f64,
        block: &mut Block,
    ) {
        match self {
            Motion::Oriented {
                segments,
                virtuals,
                sensors,
            } => {
                for &s in sensors.iter() {
                    poses.picks(s, t0, &mut block.last[s], &mut block.picks[s][..n]);
                }
                let mut q = Lanes::IDENTITY;
                for &(seg, s, rest) in segments.iter() {
                    poses.orientations(s, &block.picks[s][..n], &mut q);
                    let w = &mut block.world[seg];
                    let r = (rest.x, rest.y, rest.z, rest.w);
                    // Every lane (see `PoseStream::orientations`).
                    for i in 0..BLOCK {
                        let p = mul4((q.x[i], q.y[i], q.z[i], q.w[i]), r);
                        (w.x[i], w.y[i], w.z[i], w.w[i]) = normalize4(p.0, p.1, p.2, p.3);
                    }
                }
                // Parents' rotations are set above (a virtual joint's parent has a sensor).
                // The swing is taken in the parent's rest frame, so the virtual joint's local
                // rotation is that swing: no twist of its own.
                for v in virtuals.iter() {
                    for i in 0..n {
                        let wp = block.world[v.parent_seg].get(i);
                        let now = Skeleton::virtual_direction(
                            v.joint,
                            v.virt,
                            poses.raw(v.parent_sensor, block.picks[v.parent_sensor][i]),
                            poses.raw(v.child_sensor, block.picks[v.child_sensor][i]),
                        );
                        block.world[v.seg]
                            .set(i, (wp * swing(v.rest, wp.inverse() * now)).normalize());
                    }
                }
                // The root joint as `Skeleton::world_joints` places it (the other joints
                // follow from the offsets and rotations; only the root's position is written).
                let s = skeleton.root_sensor;
                for i in 0..n {
                    let (rh, ph) = poses.raw(s, block.picks[s][i]);
                    let root = (rh * skeleton.root_offset + ph) * scale;
                    (block.root.x[i], block.root.y[i], block.root.z[i]) = (root.x, root.y, root.z);
                }
            }
            Motion::PerFrame(rotations) => {
                let mut w = [DQuat::IDENTITY; 15];
                for i in 0..n {
                    let Some(pose) = poses.next() else {
                        break;
                    };
                    rotations(pose, &mut w);
                    let root = pose[skeleton.root_sensor].1 * scale;
                    (block.root.x[i], block.root.y[i], block.root.z[i]) = (root.x, root.y, root.z);
                    for (lanes, q) in block.world.iter_mut().zip(w) {
                        lanes.set(i, q);
                    }
                }
            }
        }
    }
}

/// A rotation that turns `from` into `to` by the shortest arc (a swing: no twist about
/// either), both normalised first (`+y` for a zero vector): the segments whose direction is
/// all the data give (positions-only bones, virtual joints).
fn swing(from: DVec3, to: DVec3) -> DQuat {
    DQuat::from_rotation_arc(from.normalize_or(DVec3::Y), to.normalize_or(DVec3::Y))
}

/// A virtual joint of the rig (see the module doc), found once.
struct VirtualSegment<'a> {
    /// Its segment (the missing part's index).
    seg: usize,
    /// The parent's segment.
    parent_seg: usize,
    /// The parent's and the child's sensors.
    parent_sensor: usize,
    child_sensor: usize,
    /// The joint spanning the missing segment, and the virtual joint.
    joint: &'a kokkaku_model::SkeletonJoint,
    virt: &'a kokkaku_model::VirtualJoint,
    /// The segment's direction at the reference frame: its rest direction, in the parent's
    /// rest frame (where every segment's rotation is the identity).
    rest: DVec3,
}

/// The rig of a 6-DOF take.
fn oriented_rig<'a>(
    skeleton: &'a Skeleton,
    poses: &PoseStream<'_>,
    t_ref: usize,
    missing: MissingParts,
) -> Rig<'a> {
    // (segment, sensor, rest alignment) of every present part, found once.
    let segments: Vec<(usize, usize, DQuat)> = skeleton
        .parts()
        .into_iter()
        .filter_map(|part| {
            let s = skeleton.sensor_of(part)?;
            Some((part.index(), s, poses.at(s, t_ref).0.inverse()))
        })
        .collect();
    let mut offsets = [DVec3::ZERO; 15];
    let mut virtuals = Vec::new();
    for j in &skeleton.joints {
        let parent_pose = poses.at(j.parent_sensor, t_ref);
        if let Some(v) = skeleton.virtual_of(j, missing) {
            // The virtual joint as any joint fixed on the parent's sensor; the child at the
            // segment's length along its rest direction (the virtual segment's rotation is
            // the identity at the reference frame, as every segment's is).
            offsets[v.part.index()] =
                parent_pose.0 * (v.proximal - skeleton.proximal_offset(j.parent));
            let rest = Skeleton::virtual_direction(j, v, parent_pose, poses.at(j.sensor, t_ref));
            offsets[j.part.index()] = rest * v.length;
            virtuals.push(VirtualSegment {
                seg: v.part.index(),
                parent_seg: j.parent.index(),
                parent_sensor: j.parent_sensor,
                child_sensor: j.sensor,
                joint: j,
                virt: v,
                rest,
            });
        } else {
            // W_p⁻¹·(joint − parent joint) = R_p(t_ref)·bone: constant over the take.
            offsets[j.part.index()] = parent_pose.0 * skeleton.bone_in_parent(j);
        }
    }
    let mut sensors: Vec<usize> = segments
        .iter()
        .map(|&(_, s, _)| s)
        .chain(
            virtuals
                .iter()
                .flat_map(|v| [v.parent_sensor, v.child_sensor]),
        )
        .chain([skeleton.root_sensor])
        .collect();
    sensors.sort_unstable();
    sensors.dedup();
    let mut ends = [None; 15];
    for &(part, end) in &skeleton.end_sites {
        if let Some(s) = skeleton.sensor_of(part) {
            ends[part.index()] =
                Some(poses.at(s, t_ref).0 * (end - skeleton.proximal_offset(part)));
        }
    }
    Rig {
        offsets,
        ends,
        motion: Motion::Oriented {
            segments,
            virtuals,
            sensors,
        },
    }
}

/// The rig of a positions-only take (see the module doc).
fn positions_only_rig<'a>(skeleton: &'a Skeleton, poses: &PoseStream<'_>, t_ref: usize) -> Rig<'a> {
    let joints_at = |pose: &dyn Fn(usize) -> SensorPose| -> [DVec3; 15] {
        let mut p = [DVec3::ZERO; 15];
        for (part, x) in skeleton.world_joints(pose) {
            p[part.index()] = x;
        }
        p
    };
    let rest_pos = joints_at(&|i| poses.at(i, t_ref));
    let mut offsets = [DVec3::ZERO; 15];
    for j in &skeleton.joints {
        offsets[j.part.index()] = rest_pos[j.part.index()] - rest_pos[j.parent.index()];
    }
    let mut ends = [None; 15];
    for &(part, _) in &skeleton.end_sites {
        let bone = skeleton.parent_of(part).map_or(DVec3::Y * 0.1, |p| {
            rest_pos[part.index()] - rest_pos[p.index()]
        });
        ends[part.index()] = Some(bone * 0.5);
    }
    let sk = skeleton;
    let rots = move |pose: &[SensorPose], w: &mut [DQuat; 15]| {
        *w = [DQuat::IDENTITY; 15];
        let cur = joints_at(&|i| pose[i]);
        for part in sk.parts() {
            let children = sk.children_of(part);
            let rest_v = |c: Part| rest_pos[c.index()] - rest_pos[part.index()];
            let cur_v = |c: Part| cur[c.index()] - cur[part.index()];
            w[part.index()] = match children.as_slice() {
                [] => sk.parent_of(part).map_or(DQuat::IDENTITY, |p| w[p.index()]),
                [c] => swing(rest_v(*c), cur_v(*c)),
                [first, rest @ ..] => {
                    let lateral = |v: &dyn Fn(Part) -> DVec3| {
                        let l: DVec3 = rest
                            .iter()
                            .filter(|c| c.side() == Some(kokkaku_model::Side::Left))
                            .map(|c| v(*c))
                            .sum();
                        let r: DVec3 = rest
                            .iter()
                            .filter(|c| c.side() == Some(kokkaku_model::Side::Right))
                            .map(|c| v(*c))
                            .sum();
                        l - r
                    };
                    let f0 = triad(rest_v(*first), lateral(&rest_v));
                    let f1 = triad(cur_v(*first), lateral(&cur_v));
                    (f1 * f0.inverse()).normalize()
                }
            };
        }
    };
    Rig {
        offsets,
        ends,
        motion: Motion::PerFrame(Box::new(rots)),
    }
}

/// The rotation of the orthonormal frame whose y is `a` and whose x lies in the plane of `a`
/// and `b`.
fn triad(a: DVec3, b: DVec3) -> DQuat {
    let y = a.normalize_or(DVec3::Y);
    let z = b.cross(y).normalize_or(y.any_orthonormal_vector());
    let x = y.cross(z);
    DQuat::from_mat3(&glam::DMat3::from_cols(x, y, z)).normalize()
}

/// The HIERARCHY section from `part` down: every joint of `tree` (`Skeleton::tree`) depth
/// first, children in [`Part::ALL`] order.
fn write_joint(
    out: &mut String,
    tree: &[(Part, Option<Part>)],
    part: Part,
    depth: usize,
    offsets: &[DVec3; 15],
    ends: &[Option<DVec3>; 15],
    scale: f64,
) {
    let ind = "\t".repeat(depth);
    let v = |x: DVec3| {
        let x = x * scale;
        format!(
            "{} {} {}",
            fmt_num(x.x, DECIMALS),
            fmt_num(x.y, DECIMALS),
            fmt_num(x.z, DECIMALS)
        )
    };
    if part == Part::Hips {
        let _ = writeln!(out, "{ind}ROOT hips\n{ind}{{");
        let _ = writeln!(out, "{ind}\tOFFSET 0.000000 0.000000 0.000000");
        let _ = writeln!(
            out,
            "{ind}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
        );
    } else {
        let _ = writeln!(out, "{ind}JOINT {}\n{ind}{{", part.name());
        let _ = writeln!(out, "{ind}\tOFFSET {}", v(offsets[part.index()]));
        let _ = writeln!(out, "{ind}\tCHANNELS 3 Zrotation Xrotation Yrotation");
    }
    for &(c, _) in tree.iter().filter(|(_, p)| *p == Some(part)) {
        write_joint(out, tree, c, depth + 1, offsets, ends, scale);
    }
    if let Some(end) = ends[part.index()] {
        let _ = writeln!(
            out,
            "{ind}\tEnd Site\n{ind}\t{{\n{ind}\t\tOFFSET {}\n{ind}\t}}",
            v(end)
        );
    }
    let _ = writeln!(out, "{ind}}}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::EulerOrder;

    /// `SplitMix64` as a float in [−1, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    #[test]
    fn fast_atan2_is_within_2e_15_of_libm() {
        let mut state = 17u64;
        let mut worst: f64 = 0.0;
        let t8 = (std::f64::consts::PI / 8.0).tan();
        for i in 0..2_000_000 {
            let (a, b) = (uniform(&mut state), uniform(&mut state));
            let (y, x) = match i % 6 {
                0 => (a, b),
                // Near the axes, the diagonals and the reduction's tan(π/8) switch.
                1 => (a * 1e-9, b),
                2 => (a, a * (1.0 + b * 1e-9)),
                3 => (a, a * t8 * (1.0 + b * 1e-9)),
                4 => (a * t8 * (1.0 + b * 1e-9), a.copysign(b)),
                // Spread over magnitudes.
                _ => (a * 10f64.powi(i % 13 - 6), b * 10f64.powi(i % 7 - 3)),
            };
            let d = (atan2_fast(y, x) - y.atan2(x)).abs();
            assert!(d <= 2e-15, "atan2({y:e}, {x:e}): off by {d:e}");
            worst = worst.max(d);
        }
        // Signed zeros and axes as libm gives them.
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
        ] {
            assert_eq!(
                atan2_fast(y, x).to_bits(),
                y.atan2(x).to_bits(),
                "atan2({y}, {x})"
            );
        }
        assert!(atan2_fast(0.0, 0.0).is_nan() && atan2_fast(-0.0, -0.0).is_nan());
        assert!(atan2_fast(1.0, f64::NAN).is_nan() && atan2_fast(f64::NAN, 1.0).is_nan());
        assert!(atan2_fast(f64::INFINITY, f64::NEG_INFINITY).is_nan());
        for (y, x) in [
            (f64::INFINITY, 1.0),
            (f64::NEG_INFINITY, -1.0),
            (1.0, f64::NEG_INFINITY),
            (-1.0, f64::INFINITY),
        ] {
            assert_eq!(
                atan2_fast(y, x).to_bits(),
                y.atan2(x).to_bits(),
                "atan2({y}, {x})"
            );
        }
        assert!(worst > 0.0, "the test should see rounding differences");
    }

    /// The channels of a sequence of rotations as the writer prints them, through a
    /// `Block` (its fast angles) and `Channels`, and through libm with `unwrap_deg`.
    fn both_ways(rotations: &[DQuat]) -> (String, String, [usize; 2]) {
        let mut channels = Channels::new();
        let mut block = Block::new(0);
        let mut out = [[0.0; BLOCK]; 45];
        let mut reference = [0.0; 3];
        let (mut fast, mut libm) = (String::new(), String::new());
        for (b, chunk) in rotations.chunks(BLOCK).enumerate() {
            for (i, &q) in chunk.iter().enumerate() {
                block.local[0].set(i, q);
            }
            zxy_deg_lanes(&block.local[0], &mut block.angles[0..3]);
            channels.block(1, &block, chunk.len(), &mut out);
            block.carry[0] = block.local[0].get(chunk.len() - 1);
            for (i, &q) in chunk.iter().enumerate() {
                let t = b * BLOCK + i;
                let (z, x, y) = zxy_deg(q);
                for (r, a) in reference.iter_mut().zip([z, x, y]) {
                    *r = unwrap_deg(a, *r, t > 0);
                }
                for c in 0..3 {
                    fast.push_str(&fmt_num(out[c][i], DECIMALS));
                    fast.push(' ');
                    libm.push_str(&fmt_num(reference[c], DECIMALS));
                    libm.push(' ');
                }
            }
        }
        (fast, libm, channels.paths)
    }

    #[test]
    fn fast_channels_print_what_libm_prints() {
        let mut state = 23u64;
        let mut seen = [0; 2];
        for _ in 0..200 {
            // A tumbling rotation (turns pile up), with now and then a jump of about half a
            // turn about one axis (unwrapping near a tie) and gimbal-locked stretches.
            let axis = DVec3::new(
                uniform(&mut state),
                uniform(&mut state),
                uniform(&mut state),
            )
            .normalize_or(DVec3::X);
            let speed = uniform(&mut state) * 0.3;
            let mut q = DQuat::from_xyzw(
                uniform(&mut state),
                uniform(&mut state),
                uniform(&mut state),
                uniform(&mut state),
            )
            .normalize();
            let mut seq = Vec::new();
            for t in 0..2000 {
                q = (DQuat::from_axis_angle(axis, speed) * q).normalize();
                let jump = uniform(&mut state);
                let shown = if jump > 0.98 {
                    (q * DQuat::from_rotation_z(
                        std::f64::consts::PI * (1.0 + 1e-10 * uniform(&mut state)),
                    ))
                    .normalize()
                } else if t % 500 < 20 {
                    (DQuat::from_rotation_z(jump)
                        * DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2)
                        * DQuat::from_rotation_y(speed * f64::from(t)))
                    .normalize()
                } else {
                    q
                };
                seq.push(shown);
            }
            let (fast, libm, paths) = both_ways(&seq);
            assert!(fast == libm, "channels differ from libm's");
            for (all, p) in seen.iter_mut().zip(paths) {
                *all += p;
            }
        }
        // Tumbling joints go through blocks a channel at a time, jumps frame by frame.
        assert!(seen[0] > 0 && seen[1] > 0, "{seen:?}");
        // A steady spin about z: the turns grow block after block (carried by `run`), and
        // now and then a block holds a value near a rounding boundary.
        let spin: Vec<DQuat> = (0..3000)
            .map(|k| DQuat::from_rotation_z(f64::from(k) * 0.087_266_462_599_716_48))
            .collect();
        let (fast, libm, paths) = both_ways(&spin);
        assert_eq!(fast, libm);
        assert!(paths[0] > 50, "{paths:?}");
        assert!(
            libm.contains(" 2880.") || libm.contains(" -2880."),
            "turns should pile up"
        );
        // Rotations that make a channel print near a rounding boundary: the exact path.
        let near: Vec<DQuat> = (0..4000)
            .map(|k| {
                let deg = 10.0 + f64::from(k) * 1e-6 + 5e-7 + 1e-13 * f64::from(k % 7);
                DQuat::from_rotation_z(-deg.to_radians())
            })
            .collect();
        let (fast, libm, _) = both_ways(&near);
        assert_eq!(fast, libm);
        // Jumps of half a turn about z, a hair either side and exactly: the turn to unwrap by
        // is a tie or nearly, so a fast angle could pick the other one; and a tumble that
        // piles up turns first, so the turns carried from frame to frame matter.
        let mut seq = Vec::new();
        let mut deg = 10.0;
        for k in 0..3000 {
            let hair = [0.0, 1e-11, -1e-11, 1e-7, -1e-7, 3e-9][k % 6];
            deg += if k % 3 == 0 { 180.0 + hair } else { 7.3 };
            seq.push(DQuat::from_rotation_z(f64::to_radians(deg)));
        }
        let (fast, libm, _) = both_ways(&seq);
        assert_eq!(fast, libm);
    }

    /// A random unit quaternion, now and then one with zero or negative-zero components, or
    /// (gimbal lock) a turn of ±90° about x between two about z and y.
    fn random_rotation(state: &mut u64, i: usize) -> DQuat {
        let mut u = || uniform(state);
        match i % 5 {
            0 => DQuat::from_xyzw(0.0, -0.0, u(), u()).normalize(),
            1 => (DQuat::from_rotation_z(u() * 3.0)
                * DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2.copysign(u()))
                * DQuat::from_rotation_y(u() * 3.0))
            .normalize(),
            _ => DQuat::from_xyzw(u(), u(), u(), u()).normalize(),
        }
    }

    #[test]
    fn angle_lanes_are_the_fast_angles_to_the_bit() {
        let mut state = 31u64;
        let mut locked = 0;
        for b in 0..6000 {
            let mut lanes = Lanes::IDENTITY;
            let mut qs = [DQuat::IDENTITY; BLOCK];
            for (i, q) in qs.iter_mut().enumerate() {
                *q = random_rotation(&mut state, b * BLOCK + i);
                if (b * BLOCK + i).is_multiple_of(997) {
                    *q = DQuat::from_xyzw(f64::NAN, 0.0, 0.0, 1.0);
                }
                lanes.set(i, *q);
            }
            let mut out = [[0.0; BLOCK]; 3];
            zxy_deg_lanes(&lanes, &mut out);
            for (i, q) in qs.iter().enumerate() {
                let (z, x, y) = zxy_deg_by(*q, atan2_fast);
                // A NaN as a NaN: which NaN an operation returns may depend on the order of
                // its operands, which vectorising may change (every NaN takes the exact path).
                let bits = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
                let got = [out[0][i], out[1][i], out[2][i]].map(bits);
                assert_eq!(got, [z, x, y].map(bits), "{q:?}");
                locked += usize::from(y == 0.0 && q.x.is_finite());
            }
        }
        assert!(locked > 0, "some rotations should be gimbal-locked");
    }

    #[test]
    fn block_local_rotations_are_glams_to_the_bit() {
        let mut state = 41u64;
        let mut block = Block::new(0);
        // Hips (root), chest on hips, head on chest: every joint kind of the stage.
        let joints = [
            (Part::Hips.index(), None),
            (Part::Chest.index(), Some(Part::Hips.index())),
            (Part::Head.index(), Some(Part::Chest.index())),
        ];
        let mut world = vec![[DQuat::IDENTITY; 3]; BLOCK];
        for (i, w) in world.iter_mut().enumerate() {
            for (k, &(seg, _)) in joints.iter().enumerate() {
                // Normalised as the rig's are, and not quite (as a sum of products leaves them).
                let q = random_rotation(&mut state, i + k) * (1.0 + 1e-12 * uniform(&mut state));
                w[k] = q;
                block.world[seg].set(i, q);
            }
        }
        let n = BLOCK - 3;
        block.local_angles(&joints);
        let bits = |q: DQuat| q.to_array().map(f64::to_bits);
        for (i, w) in world.iter().enumerate().take(n) {
            let glam = [
                w[0].normalize(),
                (w[0].inverse() * w[1]).normalize(),
                (w[1].inverse() * w[2]).normalize(),
            ];
            for (k, &q) in glam.iter().enumerate() {
                assert_eq!(bits(block.local[k].get(i)), bits(q), "frame {i} joint {k}");
                let (z, x, y) = zxy_deg_by(q, atan2_fast);
                let got = [0, 1, 2].map(|c| block.angles[3 * k + c][i].to_bits());
                assert_eq!(got, [z, x, y].map(f64::to_bits), "frame {i} joint {k}");
            }
        }
    }

    proptest::proptest! {
        /// The vectorised stages against glam and the one-lane fast angles, and the writer's
        /// channels against libm's, on any rotations (the random tests above cover the
        /// near-boundary cases these rarely hit).
        #[test]
        fn stages_and_channels_match_the_straightforward_ones(
            raw in proptest::collection::vec(
                (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, 0.0f64..1.0),
                1..3 * BLOCK,
            ),
        ) {
            // Small steps with now and then a jump, so that turns pile up and unwrap.
            let mut q = DQuat::IDENTITY;
            let rotations: Vec<DQuat> = raw
                .iter()
                .map(|&(x, y, z, w, jump)| {
                    let step = {
                        let s = DQuat::from_xyzw(x, y, z, w);
                        if s.length() > 1e-3 { s.normalize() } else { DQuat::IDENTITY }
                    };
                    q = if jump > 0.9 { step } else { (q * step.lerp(DQuat::IDENTITY, 0.9)).normalize() };
                    q
                })
                .collect();
            let (fast, libm, _) = both_ways(&rotations);
            proptest::prop_assert_eq!(fast, libm);
            let mut block = Block::new(0);
            for (i, chunk) in rotations.chunks(2).take(BLOCK).enumerate() {
                block.world[Part::Hips.index()].set(i, chunk[0]);
                block.world[Part::Chest.index()].set(i, *chunk.last().unwrap_or(&chunk[0]));
            }
            let joints = [
                (Part::Hips.index(), None),
                (Part::Chest.index(), Some(Part::Hips.index())),
            ];
            block.local_angles(&joints);
            for i in 0..BLOCK {
                let (wh, wc) = (block.world[joints[0].0].get(i), block.world[joints[1].0].get(i));
                for (k, glam) in [wh.normalize(), (wh.inverse() * wc).normalize()].into_iter().enumerate() {
                    let bits = |q: DQuat| q.to_array().map(f64::to_bits);
                    proptest::prop_assert_eq!(bits(block.local[k].get(i)), bits(glam));
                    let (z, x, y) = zxy_deg_by(glam, atan2_fast);
                    let got = [0, 1, 2].map(|c| block.angles[3 * k + c][i].to_bits());
                    proptest::prop_assert_eq!(got, [z, x, y].map(f64::to_bits));
                }
            }
        }
    }

    #[test]
    fn round_half_away_is_round_to_the_bit() {
        let mut state = 5u64;
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.499_999_999_999_999_94,
            -0.499_999_999_999_999_94,
            4_503_599_627_370_495.5,
            -4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            9.0e15,
            f64::MAX,
            f64::MIN_POSITIVE,
            -f64::from_bits(1),
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for i in 0..200_000 {
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            values.push(match i % 3 {
                0 => f64::from_bits(z),
                // Half-turn counts of unwrapped angles, halves and near-halves among them.
                1 => (z % 4001) as f64 / 2.0 - 1000.0,
                _ => (z as f64 / u64::MAX as f64 - 0.5) * 20.0,
            });
        }
        let mut nans = 0;
        for v in values {
            if v.is_nan() {
                // A NaN's payload is not kept (it prints as NaN either way).
                assert!(round_half_away(v).is_nan());
                nans += 1;
                continue;
            }
            assert_eq!(round_half_away(v).to_bits(), v.round().to_bits(), "{v:e}");
        }
        assert!(nans > 0 && round_half_away(f64::NAN).is_nan());
    }

    #[test]
    fn zxy_angles_match_the_model_to_the_bit() {
        let mut state = 11u64;
        let mut next = || {
            // SplitMix64.
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            (z ^ (z >> 31)) as f64 / u64::MAX as f64 * 2.0 - 1.0
        };
        let mut rotations: Vec<DQuat> = (0..100_000)
            .map(|_| DQuat::from_xyzw(next(), next(), next(), next()).normalize())
            .collect();
        // Gimbal lock (x = ±90°) exactly and nearly, and the identity.
        for a in [-1.3, -0.2, 0.0, 0.7, 2.9] {
            for half_pi in [
                std::f64::consts::FRAC_PI_2,
                -std::f64::consts::FRAC_PI_2,
                std::f64::consts::FRAC_PI_2 - 1e-9,
            ] {
                rotations.push(
                    (DQuat::from_rotation_z(a)
                        * DQuat::from_rotation_x(half_pi)
                        * DQuat::from_rotation_y(0.4 - a))
                    .normalize(),
                );
            }
        }
        rotations.push(DQuat::IDENTITY);
        rotations.push(DQuat::from_xyzw(0.0, 0.0, 0.0, -1.0));
        for q in rotations {
            let ours = zxy_deg(q);
            let model = EulerOrder::Zxy.angles_deg(q);
            assert_eq!(
                (ours.0.to_bits(), ours.1.to_bits(), ours.2.to_bits()),
                (model.0.to_bits(), model.1.to_bits(), model.2.to_bits()),
                "{q:?}: {ours:?} vs {model:?}"
            );
        }
    }
}
