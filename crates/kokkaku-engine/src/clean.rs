//! Clean samples: mask dropouts, repair hemisphere flips, mask outliers.
//!
//! Input: any [`Recording`] whose invariants hold (equal frame counts per channel).
//! Output: a [`CleanTake`], a view of the recording (no sample is copied) with a validity mask
//! per sample, a sign per sample (hemisphere repair), an optional mirror (left-handed files),
//! and per-sensor [`CleaningCounts`]. A valid sample of a `CleanTake` is finite, not a zero
//! record, not a frozen repeat, on the body's side of the transmitter and not a lone spike.
//!
//! Why these rules: magnetic trackers emit frames of zeros, repeat the last record while a
//! sensor drops out, and report positions of the wrong hemisphere (all three coordinates
//! negated about the transmitter) when a sensor crosses the transmitter's plane. One such
//! sample moves a mean and blows up a variance; a joint fit with 5 % zero records left in gets
//! the skeleton wrong (`labelling.md`).

use std::ops::Range;
use std::sync::OnceLock;

use glam::{DMat3, DQuat, DVec3};
use kokkaku_model::{Recording, Sensor};

use crate::Handedness;

/// What cleaning did to one sensor.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct CleaningCounts {
    /// Samples the reader already marked invalid.
    pub reader_invalid: usize,
    /// Zero records (position exactly at the origin).
    pub zero_records: usize,
    /// Frozen repeats (position and orientation exactly equal to the previous sample).
    pub frozen: usize,
    /// Samples with a NaN or infinite value.
    pub nan: usize,
    /// Samples whose position was negated back into the body's hemisphere.
    pub flips_repaired: usize,
    /// Lone spikes masked as outliers.
    pub outliers_masked: usize,
    /// Samples left valid.
    pub valid: usize,
}

/// A cleaned view of a recording over a frame range: validity masks, hemisphere repair and
/// the handedness mirror, without copying the samples.
// Four independent facts about the take, not a state machine in disguise.
#[allow(clippy::struct_excessive_bools)]
#[derive(Clone, Debug)]
pub struct CleanTake<'a> {
    rec: &'a Recording,
    start: usize,
    len: usize,
    /// Per sensor, per frame (`i * len + t`).
    valid: Vec<bool>,
    /// Per sensor, per frame: `true` where the stored position is negated (flip repair).
    negate: Vec<bool>,
    /// Mirror x (left-handed source).
    mirror: bool,
    /// Negate every position (the whole take was in the other hemisphere).
    reflected: bool,
    oriented: bool,
    scale: f64,
    /// Per sensor, in file order.
    pub counts: Vec<CleaningCounts>,
    /// What cleaning found worth saying (many dropouts, a sensor with no valid sample).
    pub warnings: Vec<String>,
    /// The up decision's floor spreads, which do not depend on the plan it is asked about:
    /// kept for the frames and reflection of the first request (see [`Self::floors`]).
    floors: OnceLock<(Vec<usize>, bool, [f64; 6])>,
    /// Every reader-valid sample in the range keeps the recording's invariants (finite
    /// position, unit orientation; [`kokkaku_model::Sensor::sound_position`]): cleaning
    /// reads every sample anyway, so [`crate::label`] needs no pass of its own over them.
    pub(crate) samples_sound: bool,
}

impl<'a> CleanTake<'a> {
    /// The recording this view is of.
    pub fn recording(&self) -> &'a Recording {
        self.rec
    }

    /// Number of sensors.
    pub fn sensors(&self) -> usize {
        self.rec.sensors.len()
    }

    /// Number of frames in the view.
    pub fn frames(&self) -> usize {
        self.len
    }

    /// The recording's frame index of the view's frame 0.
    pub fn frame_offset(&self) -> usize {
        self.start
    }

    /// `true` when every sensor has orientations.
    pub fn has_orientations(&self) -> bool {
        self.oriented
    }

    /// A robust body size (median distance of a sensor from the body's median point), in the
    /// recording's length unit; thresholds are relative to it so that units do not matter.
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// Whether sample `t` of sensor `i` is valid.
    #[inline]
    pub fn valid(&self, i: usize, t: usize) -> bool {
        self.valid[i * self.len + t]
    }

    /// The validity mask of sensor `i`.
    pub fn valid_mask(&self, i: usize) -> &[bool] {
        &self.valid[i * self.len..(i + 1) * self.len]
    }

    /// Number of valid samples of sensor `i`.
    pub fn valid_count(&self, i: usize) -> usize {
        self.valid_mask(i).iter().filter(|v| **v).count()
    }

    /// The cleaned position of sensor `i` at view frame `t` (flip repaired, mirrored,
    /// reflected as decided).
    #[inline]
    pub fn position(&self, i: usize, t: usize) -> DVec3 {
        let mut p = self.rec.sensors[i].positions[self.start + t];
        if self.negate[i * self.len + t] != self.reflected {
            p = -p;
        }
        if self.mirror {
            p.x = -p.x;
        }
        p
    }

    /// The orientation of sensor `i` at view frame `t` as a rotation matrix (sensor to
    /// canonical frame), mirrored where the source was left-handed.
    #[inline]
    pub fn rotation(&self, i: usize, t: usize) -> Option<DMat3> {
        let q = self.rec.sensors[i].orientations.as_ref()?[self.start + t];
        let m = DMat3::from_quat(q);
        Some(if self.mirror { mirror_rotation(m) } else { m })
    }

    /// Sensor `i`'s view (its validity and cleaned positions frame by frame), for loops over
    /// one sensor's frames: the sensor's rows looked up once, not once per sample.
    pub(crate) fn track(&self, i: usize) -> Track<'_> {
        let row = i * self.len..(i + 1) * self.len;
        Track {
            raw: &self.rec.sensors[i].positions[self.start..self.start + self.len],
            valid: &self.valid[row.clone()],
            negate: &self.negate[row],
            reflected: self.reflected,
            mirror: self.mirror,
        }
    }

    /// Sensor `i`'s orientations over the view (view frame `t` at `t`), if it has them.
    pub(crate) fn orientations(&self, i: usize) -> Option<&'a [DQuat]> {
        let o = self.rec.sensors[i].orientations.as_ref()?;
        Some(&o[self.start..self.start + self.len])
    }

    /// [`Self::rotation`] of an orientation `q` of the take.
    #[inline]
    pub(crate) fn rotation_of(&self, q: DQuat) -> DMat3 {
        let m = DMat3::from_quat(q);
        if self.mirror { mirror_rotation(m) } else { m }
    }

    /// Whether the whole take was point-reflected back into the body's hemisphere.
    pub fn reflected(&self) -> bool {
        self.reflected
    }

    /// Point-reflects every position (the take started in the wrong hemisphere of the
    /// transmitter; only the declared up can tell, see `labelling.md`).
    pub fn set_reflected(&mut self, reflected: bool) {
        self.reflected = reflected;
    }

    /// The floor spreads of `frames` (`up.rs`), computed by `compute` unless the first
    /// request was for the same frames and reflection: every plan the labelling weighs asks
    /// for them, and they depend only on the take.
    pub(crate) fn floors(&self, frames: &[usize], compute: impl FnOnce() -> [f64; 6]) -> [f64; 6] {
        if let Some((f, reflected, v)) = self.floors.get()
            && f == frames
            && *reflected == self.reflected
        {
            return *v;
        }
        let v = compute();
        // Only the first request is kept; later ones with other frames just compute.
        let _ = self.floors.set((frames.to_vec(), self.reflected, v));
        v
    }

    /// Whether x is mirrored (left-handed source).
    pub fn mirrored(&self) -> bool {
        self.mirror
    }

    /// Up to `max` view frames, evenly spread over the frames where at least `min_frac` of
    /// the sensors are valid; sorted ascending.
    pub fn spread_frames(&self, max: usize, min_frac: f64) -> Vec<usize> {
        let n = self.sensors();
        let need = ((n as f64) * min_frac).ceil() as usize;
        // Valid sensors per frame, summed row by row (each row a contiguous mask); in bytes
        // where no count can pass 255, so that one vector instruction adds sixteen frames.
        let mut valid_at = vec![0u32; self.len];
        if u8::try_from(n).is_ok() {
            let mut bytes = vec![0u8; self.len];
            for i in 0..n {
                for (c, v) in bytes.iter_mut().zip(self.valid_mask(i)) {
                    *c += u8::from(*v);
                }
            }
            for (c, b) in valid_at.iter_mut().zip(&bytes) {
                *c = u32::from(*b);
            }
        } else {
            for i in 0..n {
                for (c, v) in valid_at.iter_mut().zip(self.valid_mask(i)) {
                    *c += u32::from(*v);
                }
            }
        }
        // Where every frame qualifies (most takes), the spread of `0..len` without the list.
        if valid_at.iter().all(|&c| c as usize >= need) {
            return spread_range(self.len, max);
        }
        let good: Vec<usize> = (0..self.len)
            .filter(|&t| valid_at[t] as usize >= need)
            .collect();
        spread(&good, max)
    }
}

/// One sensor of a [`CleanTake`] (see [`CleanTake::track`]).
pub(crate) struct Track<'t> {
    raw: &'t [DVec3],
    valid: &'t [bool],
    negate: &'t [bool],
    reflected: bool,
    mirror: bool,
}

impl Track<'_> {
    /// [`CleanTake::valid`] of this sensor.
    #[inline]
    pub(crate) fn valid(&self, t: usize) -> bool {
        self.valid[t]
    }

    /// [`CleanTake::position`] of this sensor, the same operations.
    #[inline]
    pub(crate) fn position(&self, t: usize) -> DVec3 {
        let mut p = self.raw[t];
        if self.negate[t] != self.reflected {
            p = -p;
        }
        if self.mirror {
            p.x = -p.x;
        }
        p
    }
}

/// Up to `max` of the indices `0..len`, evenly spread: [`spread`] of `0..len` without the
/// list.
pub(crate) fn spread_range(len: usize, max: usize) -> Vec<usize> {
    if len <= max || max == 0 {
        return (0..len).collect();
    }
    (0..max).map(|k| (k * len + len / 2) / max).collect()
}

/// Up to `max` elements of `items`, evenly spread (all of them if there are few).
pub(crate) fn spread(items: &[usize], max: usize) -> Vec<usize> {
    if items.len() <= max || max == 0 {
        return items.to_vec();
    }
    (0..max)
        .map(|k| items[(k * items.len() + items.len() / 2) / max])
        .collect()
}

/// M·R·M for M = diag(−1, 1, 1): a rotation seen in the x-mirrored frame.
fn mirror_rotation(m: DMat3) -> DMat3 {
    let mut c = m.to_cols_array_2d();
    // Entry (row r, col c) changes sign when exactly one of r, c is x (index 0).
    for (col, column) in c.iter_mut().enumerate() {
        for (row, v) in column.iter_mut().enumerate() {
            if (row == 0) != (col == 0) {
                *v = -*v;
            }
        }
    }
    DMat3::from_cols_array_2d(&c)
}

fn finite_quat(q: DQuat) -> bool {
    q.is_finite()
}

/// Cleans a recording over `frames` (clamped; all frames when `None`), mirroring x for a
/// left-handed source.
///
/// Why one pass per sensor: a take's samples (15 sensors × 4,576 frames of position and
/// orientation, about 4 MB) do not stay in the core's cache between passes, and reading them
/// is most of the cost. So the body scale comes first from a few spread frames (with the
/// validity rules applied locally there), then each sensor is read once, start to finish
/// (`sweep`): dropouts, exact repeats, flips, the step sample and the few windows that could
/// be lone spikes, which are decided once the typical step is known. Whether a repeat is a
/// dropout depends on the other sensors (three or more repeating at once is a body held still
/// in noise-free data); the sweep takes every repeat for a dropout, and the rare sensor with a
/// repeat shared by three or more is swept again knowing that. The hemisphere alignment looks
/// at a few frames at the end.
pub fn clean(
    recording: &Recording,
    frames: Option<Range<usize>>,
    handedness: Handedness,
) -> CleanTake<'_> {
    clean_using(recording, frames, handedness, Kernel::detect())
}

/// How the sweep's loop is compiled: for the baseline instruction set, or for AVX2 where the
/// processor has it (the same operations on wider registers, so the same bits: the tests
/// hold the two to it). The sweep is most of cleaning's time, and cleaning most of a long
/// take's labelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kernel {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Kernel {
    /// The widest this processor runs.
    pub(crate) fn detect() -> Kernel {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Kernel::Avx2;
        }
        Kernel::Baseline
    }
}

/// [`clean`] with the sweep compiled as `kernel` says (which must be one [`Kernel::detect`]
/// allows).
pub(crate) fn clean_using(
    recording: &Recording,
    frames: Option<Range<usize>>,
    handedness: Handedness,
    kernel: Kernel,
) -> CleanTake<'_> {
    let total = recording.frame_count();
    let range = frames.map_or(0..total, |r| r.start.min(total)..r.end.min(total));
    let (start, len) = (range.start, range.end.saturating_sub(range.start));
    let n = recording.sensors.len();
    let mut take = CleanTake {
        rec: recording,
        start,
        len,
        valid: vec![false; n * len],
        negate: vec![false; n * len],
        mirror: handedness == Handedness::Left,
        reflected: false,
        oriented: recording.has_orientations(),
        scale: body_scale(recording, start, len),
        counts: vec![CleaningCounts::default(); n],
        warnings: Vec::new(),
        floors: OnceLock::new(),
        samples_sound: true,
    };
    let mut scratch = Scratch::default();
    let mut repeats: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut spikes: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let (counts, unsound) = sweep(
            &mut take,
            kernel,
            i,
            None,
            &mut repeats[i],
            &mut spikes[i],
            &mut scratch,
        );
        take.counts[i] = counts;
        take.samples_sound &= !unsound;
    }
    // Sensors that repeat at the same frame, three or more at once, are a body held still in
    // noise-free data, not dropouts (a tracker drops one sensor at a time, and real data
    // always jitter): those repeats stay valid.
    let mut at_once = vec![0u8; len];
    for r in &repeats {
        for &t in r {
            at_once[t] = at_once[t].saturating_add(1);
        }
    }
    for i in 0..n {
        if repeats[i].iter().any(|&t| at_once[t] >= 3) {
            let row = i * len..(i + 1) * len;
            take.valid[row.clone()].fill(false);
            take.negate[row].fill(false);
            let mut again = Vec::new();
            spikes[i].clear();
            take.counts[i] = sweep(
                &mut take,
                kernel,
                i,
                Some(&at_once),
                &mut again,
                &mut spikes[i],
                &mut scratch,
            )
            .0;
        }
    }
    // The alignment looks at the samples as they were before spike masking.
    set_samples(&mut take, &spikes, true);
    let turned = align_hemispheres(&mut take);
    let runs = align_runs(&mut take);
    set_samples(&mut take, &spikes, false);
    for (i, c) in take.counts.iter_mut().enumerate() {
        if runs[i] {
            // Runs changed sign: count the repaired samples again.
            let row = i * len..(i + 1) * len;
            c.flips_repaired = take.valid[row.clone()]
                .iter()
                .zip(&take.negate[row])
                .filter(|&(&v, &neg)| v && neg)
                .count();
        } else if turned[i] {
            // Every valid sample changed its sign: the repaired ones are now the others.
            c.flips_repaired = c.valid - c.flips_repaired;
        }
    }
    for (i, s) in recording.sensors.iter().enumerate() {
        let v = take.counts[i].valid;
        if len > 0 && v * 2 < len {
            take.warnings.push(format!(
                "sensor `{}`: only {v} of {len} samples valid after cleaning",
                s.name
            ));
        }
    }
    take
}

/// Sets the validity of the listed samples of every sensor.
fn set_samples(take: &mut CleanTake<'_>, lists: &[Vec<usize>], valid: bool) {
    let len = take.len;
    for (i, l) in lists.iter().enumerate() {
        for &t in l {
            take.valid[i * len + t] = valid;
        }
    }
}

/// Whether a sample passes the reader's mark, finiteness and the zero-record test.
#[inline]
fn plain(s: &Sensor, t: usize) -> bool {
    let p = s.positions[t];
    s.valid[t]
        && p.is_finite()
        && s.orientations.as_ref().is_none_or(|o| finite_quat(o[t]))
        && p != DVec3::ZERO
}

/// Whether sample `t` (recording index, view starting at `start`) exactly repeats the previous
/// record: the tracker re-sent stale data. The first sample of a run is genuine and stays, and
/// the whole run goes, since each repeat equals its predecessor.
#[inline]
fn repeats(s: &Sensor, start: usize, t: usize) -> bool {
    t > start
        && s.positions[t - 1] == s.positions[t]
        && s.orientations.as_ref().is_none_or(|o| o[t - 1] == o[t])
}

/// Three consecutive valid samples (view frames `a`, `b`, `c`) whose middle one could be a
/// lone spike whatever the typical step turns out to be: both steps longer than the smallest
/// threshold, or both turns wider than the angle threshold. `d1`, `d2` are the squared
/// flip-repaired steps a–b and b–c, `c1`, `c2` the |q·q| of the same pairs.
#[derive(Clone, Copy, Debug)]
struct SpikeCandidate {
    a: usize,
    b: usize,
    c: usize,
    d1: f64,
    d2: f64,
    c1: f64,
    c2: f64,
}

/// Buffers one sensor's sweep needs, reused from sensor to sensor.
#[derive(Default)]
struct Scratch {
    /// Sampled squared steps as [`total_key`]s (their median is all that is asked of them).
    steps: Vec<i64>,
    candidates: Vec<SpikeCandidate>,
}

/// |q₁·q₂| = cos(angle / 2): an angle over 0.6 rad is a dot under cos 0.3. Only then is the
/// angle itself worth an acos.
fn spike_cos_min() -> f64 {
    0.3f64.cos()
}

/// Cleans sensor `i` start to finish in one read of its samples: marks reader-invalid,
/// non-finite, zero and frozen samples invalid, repairs hemisphere flips, masks lone spikes
/// (listed in `spikes`) and returns the sensor's counts, and whether a reader-valid sample
/// broke the recording's invariants. Every exact repeat of the previous record is listed in
/// `repeats`; it is a frozen dropout unless `at_once` (how many sensors repeat at each
/// frame; `None`: not known yet, so none is spared) says three or more sensors repeat there.
fn sweep(
    take: &mut CleanTake<'_>,
    kernel: Kernel,
    i: usize,
    at_once: Option<&[u8]>,
    repeats: &mut Vec<usize>,
    spikes: &mut Vec<usize>,
    scratch: &mut Scratch,
) -> (CleaningCounts, bool) {
    let (len, start, scale) = (take.len, take.start, take.scale);
    let sensor = &take.rec.sensors[i];
    let raw = &sensor.positions[start..start + len];
    let read_ok = &sensor.valid[start..start + len];
    let valid = &mut take.valid[i * len..(i + 1) * len];
    let negate = &mut take.negate[i * len..(i + 1) * len];
    let rows = Rows {
        raw,
        read_ok,
        ori: sensor.orientations.as_ref().map(|o| &o[start..start + len]),
        scale,
        at_once,
    };
    let out = SweepOut {
        valid,
        negate,
        repeats,
        spikes,
        scratch,
    };
    match kernel {
        Kernel::Baseline => sweep_any(&rows, out),
        #[cfg(target_arch = "x86_64")]
        #[allow(unsafe_code)]
        // SAFETY: `sweep_avx2` needs AVX2, and `Kernel::Avx2` is only ever what
        // `Kernel::detect` found the processor to have.
        Kernel::Avx2 => unsafe { sweep_avx2(&rows, out) },
    }
}

/// [`sweep_rows`] for a sensor with or without orientations.
// Always inlined: into `sweep_avx2` too, which compiles it for AVX2.
#[allow(clippy::inline_always)]
#[inline(always)]
fn sweep_any(rows: &Rows<'_>, out: SweepOut<'_>) -> (CleaningCounts, bool) {
    match rows.ori {
        Some(o) => sweep_rows::<true>(rows, o, out),
        None => sweep_rows::<false>(rows, &[], out),
    }
}

/// [`sweep_any`] compiled for AVX2: every function of the sweep's loop is inlined into it
/// (`inline(always)`), so that all of it is.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sweep_avx2(rows: &Rows<'_>, out: SweepOut<'_>) -> (CleaningCounts, bool) {
    sweep_any(rows, out)
}

/// One sensor's outputs of [`sweep_rows`]: its masks, the repeats and spikes it lists, and
/// the buffers it reuses.
struct SweepOut<'o> {
    valid: &'o mut [bool],
    negate: &'o mut [bool],
    repeats: &'o mut Vec<usize>,
    spikes: &'o mut Vec<usize>,
    scratch: &'o mut Scratch,
}

/// One sensor's read-only inputs to [`sweep_rows`].
struct Rows<'r> {
    raw: &'r [DVec3],
    read_ok: &'r [bool],
    ori: Option<&'r [DQuat]>,
    scale: f64,
    at_once: Option<&'r [u8]>,
}

/// Samples per block of the sweep's fast path.
const BLOCK: usize = 32;

/// The running state of one sensor's sweep, sample by sample: the flip state, the last two
/// valid samples, the counts, and what the spike decision needs afterwards.
struct Sweeper<'r, const ORIENTED: bool> {
    raw: &'r [DVec3],
    read_ok: &'r [bool],
    /// The sensor's orientations when `ORIENTED`, empty otherwise.
    ori: &'r [DQuat],
    at_once: Option<&'r [u8]>,
    valid: &'r mut [bool],
    negate: &'r mut [bool],
    repeats: &'r mut Vec<usize>,
    steps: &'r mut Vec<i64>,
    candidates: &'r mut Vec<SpikeCandidate>,
    counts: CleaningCounts,
    /// Squared length of a jump that may be a hemisphere flip.
    jump2: f64,
    /// Squared smallest spike step (see [`sweep_rows`]).
    lo2: f64,
    cos_min: f64,
    /// Samples after an odd number of sign jumps are negated, so the sensor stays in the
    /// hemisphere it started in.
    flipped: bool,
    /// The previous valid sample: raw position, whether it was negated, orientation, frame.
    s: DVec3,
    was_flipped: bool,
    qs: DQuat,
    b: usize,
    /// The valid sample before that one (frame), and the squared flip-repaired step and
    /// |q·q| between the two.
    a: usize,
    d1: f64,
    c1: f64,
    /// Valid samples so far, and how many of them are negated.
    count: usize,
    negated: usize,
    /// A reader-valid sample broke the recording's invariants (a position not finite, an
    /// orientation not unit): tested here, where every sample is read anyway, instead of
    /// in a pass of its own before cleaning (see [`CleanTake::samples_sound`]).
    unsound: bool,
}

impl<const ORIENTED: bool> Sweeper<'_, ORIENTED> {
    #[inline]
    fn quat(&self, t: usize) -> DQuat {
        if ORIENTED {
            self.ori[t]
        } else {
            DQuat::IDENTITY
        }
    }

    /// One sample, every rule in full.
    // Always inlined: into `sweep_avx2` too, which compiles it for AVX2.
    #[allow(clippy::inline_always)]
    #[inline(always)]
    fn sample(&mut self, t: usize) {
        let p = self.raw[t];
        if !self.read_ok[t] {
            self.counts.reader_invalid += 1;
            return;
        }
        let q = self.quat(t);
        self.unsound |= !(Sensor::sound_position(p) & (!ORIENTED || Sensor::sound_orientation(q)));
        // A sum of finite numbers may overflow, but a sum with a NaN or infinity in it is
        // never finite: one test per sample, the exact one only when it fails.
        if !finite_sum::<ORIENTED>(p, q).is_finite()
            && (!p.is_finite() || (ORIENTED && !finite_quat(q)))
        {
            self.counts.nan += 1;
            return;
        }
        if p == DVec3::ZERO {
            self.counts.zero_records += 1;
            return;
        }
        // A repeat of the previous record, or of the last valid one across a dropout: a
        // tracker that re-sends stale data may send zeros in the middle of the run.
        let stale = (t > 0 && self.raw[t - 1] == p && (!ORIENTED || self.ori[t - 1] == q))
            || (self.count > 0 && self.b + 1 < t && self.s == p && (!ORIENTED || self.qs == q));
        if stale {
            self.repeats.push(t);
            if self.at_once.is_none_or(|at| at[t] < 3) {
                self.counts.frozen += 1;
                return;
            }
        }
        self.valid[t] = true;
        if self.count > 0 {
            let s = self.s;
            let step2 = p.distance_squared(s);
            // p ≈ −s: the sum is short compared with the jump. A sensor that really moves
            // fast near the transmitter also makes a short sum, hence the jump threshold.
            // (Squared: no root per sample.)
            if step2 > self.jump2 && (p + s).length_squared() < 0.35 * 0.35 * step2 {
                self.flipped = !self.flipped;
            }
            // The step between the flip-repaired positions (negation is exact, so this is
            // bit for bit the distance of the repaired samples).
            let d2 = if self.was_flipped == self.flipped {
                step2
            } else {
                (p + s).length_squared()
            };
            if self.count.is_multiple_of(8) {
                self.steps.push(total_key(d2));
            }
            let c2 = if ORIENTED { self.qs.dot(q).abs() } else { 1.0 };
            let (d1, c1) = (self.d1, self.c1);
            if self.count >= 2
                && ((d1 > self.lo2 && d2 > self.lo2)
                    || (ORIENTED && c1 < self.cos_min && c2 < self.cos_min))
            {
                self.candidates.push(SpikeCandidate {
                    a: self.a,
                    b: self.b,
                    c: t,
                    d1,
                    d2,
                    c1,
                    c2,
                });
            }
            (self.d1, self.c1) = (d2, c2);
        }
        self.negate[t] = self.flipped;
        self.negated += usize::from(self.flipped);
        self.a = self.b;
        (self.s, self.was_flipped, self.qs, self.b) = (p, self.flipped, q, t);
        self.count += 1;
    }

    /// The block `t0..t0 + BLOCK` at once, if the previous sample was valid and every sample
    /// of the block is plain, no repeat and too short a step from its predecessor to be a
    /// flip: then all are valid and none flips, and the rules reduce to bookkeeping and the
    /// spike windows. Returns `false`, having changed nothing, otherwise. The tests run
    /// branch-free over the block, so the loop is free of the per-sample decisions.
    ///
    /// Finiteness needs no test of its own here: the predecessor is finite (valid, or tested
    /// in this block), so a step to a NaN or infinite position is NaN or infinite and fails
    /// `≤ jump²`; an orientation passes only with a squared length near one, so it is finite.
    /// A block with an unsound orientation (the invariant broken) goes sample by sample, which
    /// marks the take unsound.
    // `&` on booleans on purpose: every test is evaluated, so the loop has no branch.
    #[allow(clippy::needless_bitwise_bool)]
    // Always inlined: into `sweep_avx2` too, which compiles it for AVX2.
    #[allow(clippy::inline_always)]
    #[inline(always)]
    fn block(&mut self, t0: usize) -> bool {
        let t1 = t0 + BLOCK;
        if self.count == 0 || self.b + 1 != t0 || t1 > self.raw.len() {
            return false;
        }
        let (jump2, lo2, cos_min) = (self.jump2, self.lo2, self.cos_min);
        let mut step2 = [0.0f64; BLOCK];
        let mut cosine = [1.0f64; BLOCK];
        // Folded, not `all`: no exit per sample, so the test is a few vector instructions.
        if !self.read_ok[t0..t1].iter().fold(true, |a, &v| a & v) {
            return false;
        }
        // The previous valid sample is the one just before the block (`b + 1 == t0`), so each
        // step is between neighbours in the array: pairs of a window, no value carried from
        // one sample to the next. The block's rows as arrays of a fixed length, so the loop
        // indexes without bounds checks; positions and orientations in one loop, each sample
        // read once.
        let Ok(raw) = <&[DVec3; BLOCK + 1]>::try_from(&self.raw[t0 - 1..t1]) else {
            return false;
        };
        let ori: &[DQuat] = if ORIENTED { &self.ori[t0 - 1..t1] } else { &[] };
        let ori = <&[DQuat; BLOCK + 1]>::try_from(ori).ok();
        let (mut ok, mut far) = (true, false);
        for k in 0..BLOCK {
            let p = raw[k + 1];
            let d = p.distance_squared(raw[k]);
            step2[k] = d;
            // A step over zero is no exact repeat; NaN fails every comparison.
            ok &= (p != DVec3::ZERO) & (d > 0.0) & (d <= jump2);
            far |= d > lo2;
            // Every position passing is finite. An orientation passes where it keeps the
            // recording's invariant and is no NaN: then it is finite (its squared length is
            // near one), and so is its turn from the finite one before. Any other (not
            // finite, or not unit: the take is unsound) sends the block sample by sample,
            // which decides it as ever.
            if let Some(ori) = ori {
                let q = ori[k + 1];
                let c = ori[k].dot(q).abs();
                cosine[k] = c;
                far |= c < cos_min;
                ok &= Sensor::sound_orientation(q) & !q.length_squared().is_nan();
            }
        }
        if !ok {
            return false;
        }
        // No step is over jump², so no flip: the repaired steps are the raw ones.
        if far {
            // Windows ending in the block whose middle could be a spike, as `sample` finds
            // them: bit k of `long` (`wide`) says the step (turn) into sample k is over the
            // threshold, bit 0 of the shifted masks the one into the last valid sample
            // before the block, so a window is two adjacent bits.
            let (mut long, mut wide) = (0u64, 0u64);
            for k in 0..BLOCK {
                long |= u64::from(step2[k] > lo2) << (k + 1);
                wide |= u64::from(ORIENTED && cosine[k] < cos_min) << (k + 1);
            }
            // The window ending at the block's first sample needs two valid samples before.
            if self.count >= 2 {
                long |= u64::from(self.d1 > lo2);
                wide |= u64::from(ORIENTED && self.c1 < cos_min);
            }
            let mut ends = (long & (long >> 1)) | (wide & (wide >> 1));
            while ends != 0 {
                let k = ends.trailing_zeros() as usize;
                ends &= ends - 1;
                let (d1, c1, a, b) = if k == 0 {
                    (self.d1, self.c1, self.a, self.b)
                } else {
                    (step2[k - 1], cosine[k - 1], t0 + k - 2, t0 + k - 1)
                };
                self.candidates.push(SpikeCandidate {
                    a,
                    b,
                    c: t0 + k,
                    d1,
                    d2: step2[k],
                    c1,
                    c2: cosine[k],
                });
            }
        }
        // Every eighth valid sample's step, counted from the sweep's first (a plain loop: a
        // stepped iterator's fold costs more than the four pushes).
        let mut k = (8 - self.count % 8) % 8;
        while k < BLOCK {
            self.steps.push(total_key(step2[k]));
            k += 8;
        }
        self.valid[t0..t1].fill(true);
        self.negate[t0..t1].fill(self.flipped);
        self.negated += if self.flipped { BLOCK } else { 0 };
        self.count += BLOCK;
        self.a = t1 - 2;
        self.b = t1 - 1;
        self.s = self.raw[t1 - 1];
        self.was_flipped = self.flipped;
        self.qs = self.quat(t1 - 1);
        (self.d1, self.c1) = (step2[BLOCK - 1], cosine[BLOCK - 1]);
        true
    }
}

/// The sum of a sample's numbers: finite only if every one of them is.
#[inline]
fn finite_sum<const ORIENTED: bool>(p: DVec3, q: DQuat) -> f64 {
    if ORIENTED {
        (p.x + p.y + p.z) + ((q.x + q.y) + (q.z + q.w))
    } else {
        p.x + p.y + p.z
    }
}

/// The body of [`sweep`], monomorphised on whether the sensor has orientations (`ori` is
/// empty when it has not), so the per-sample loop carries no test of that. Blocks of plain,
/// calm samples (the bulk of any take) go through [`Sweeper::block`]; a block with anything
/// in it to decide is done sample by sample.
// Always inlined: into `sweep_avx2` too, which compiles it for AVX2.
#[allow(clippy::inline_always)]
#[inline(always)]
fn sweep_rows<const ORIENTED: bool>(
    rows: &Rows<'_>,
    ori: &[DQuat],
    out: SweepOut<'_>,
) -> (CleaningCounts, bool) {
    let SweepOut {
        valid,
        negate,
        repeats,
        spikes,
        scratch,
    } = out;
    let (raw, len) = (rows.raw, rows.raw.len());
    debug_assert!(!ORIENTED || ori.len() == len);
    scratch.steps.clear();
    scratch.candidates.clear();
    // Spike thresholds: the step threshold τ is known only after the sweep, but it is never
    // below `lo` (see below), so only windows with both steps over `lo` need a second look.
    let lo = 0.1 * rows.scale;
    let mut w = Sweeper::<ORIENTED> {
        raw,
        read_ok: rows.read_ok,
        ori,
        at_once: rows.at_once,
        valid,
        negate,
        repeats,
        steps: &mut scratch.steps,
        candidates: &mut scratch.candidates,
        counts: CleaningCounts::default(),
        jump2: (0.2 * rows.scale).powi(2),
        lo2: lo * lo,
        cos_min: spike_cos_min(),
        flipped: false,
        s: DVec3::ZERO,
        was_flipped: false,
        qs: DQuat::IDENTITY,
        b: 0,
        a: 0,
        d1: 0.0,
        c1: 1.0,
        count: 0,
        negated: 0,
        unsound: false,
    };
    let mut t = 0;
    while t < len {
        if w.block(t) {
            t += BLOCK;
        } else {
            // The whole block sample by sample, so a failing block costs its length once.
            let end = (t + BLOCK).min(len);
            for u in t..end {
                w.sample(u);
            }
            t = end;
        }
    }
    let Sweeper {
        count,
        mut negated,
        counts: mut c,
        valid,
        negate,
        steps,
        candidates,
        unsound,
        ..
    } = w;
    let cos_min = spike_cos_min();
    let quat = |t: usize| if ORIENTED { ori[t] } else { DQuat::IDENTITY };
    let mut kept = count;
    // Without a window that could be a spike there is nothing to decide, and the typical
    // step (a median over the sampled steps) is not needed.
    if count >= 5 && !candidates.is_empty() {
        let med = median_of_keys(steps).sqrt();
        // Never below `lo`, so τ² ≥ lo² (rounding is monotonic): the candidates are every
        // window that can pass.
        let tau = lo.max(8.0 * med);
        let tau2 = tau * tau;
        let ang = |x: DQuat, y: DQuat| 2.0 * x.dot(y).abs().min(1.0).acos();
        let repaired = |t: usize| if negate[t] { -raw[t] } else { raw[t] };
        let before = spikes.len();
        for w in candidates.iter() {
            let m2 = w.d1.min(w.d2);
            // Far from both neighbours (m > τ) that agree with each other (d₀ < m / 2).
            let mut spike = m2 > tau2 && repaired(w.a).distance_squared(repaired(w.c)) < 0.25 * m2;
            if !spike && ORIENTED && w.c1.max(w.c2) < cos_min {
                let (qa, qb, qc) = (quat(w.a), quat(w.b), quat(w.c));
                let m = ang(qa, qb).min(ang(qb, qc));
                spike = m > 0.6 && ang(qa, qc) < 0.5 * m;
            }
            if spike {
                spikes.push(w.b);
            }
        }
        // A masked sample stayed in the windows above: the decision is on the samples as
        // they came.
        for &t in &spikes[before..] {
            valid[t] = false;
            negated -= usize::from(negate[t]);
        }
        kept -= spikes.len() - before;
        c.outliers_masked = spikes.len() - before;
    }
    c.valid = kept;
    c.flips_repaired = negated;
    (c, unsound)
}

/// Median distance of a valid sensor from the coordinate-wise median of the valid sensors,
/// over a few spread frames: robust to flipped and dropped samples. Validity is decided
/// locally at those frames by the same rules as the sweep (a repeat of the previous record is
/// a dropout unless three or more sensors repeat at once), so the scale is known before any
/// sensor is cleaned.
fn body_scale(rec: &Recording, start: usize, len: usize) -> f64 {
    let n = rec.sensors.len();
    let frames = spread_range(len, 64);
    // Distances and coordinates as `total_key`s: only their medians are asked for.
    let mut dists: Vec<i64> = Vec::with_capacity(frames.len() * n);
    let mut buf: Vec<i64> = Vec::with_capacity(n);
    let mut pts: Vec<DVec3> = Vec::with_capacity(n);
    let mut state: Vec<(bool, bool)> = Vec::with_capacity(n);
    for t in frames {
        let t = start + t;
        state.clear();
        state.extend(rec.sensors.iter().map(|s| {
            let ok = plain(s, t);
            (ok, ok && repeats(s, start, t))
        }));
        let still = state.iter().filter(|s| s.1).count() >= 3;
        pts.clear();
        pts.extend(
            rec.sensors
                .iter()
                .zip(&state)
                .filter(|(_, (ok, rep))| *ok && (!rep || still))
                .map(|(s, _)| s.positions[t]),
        );
        if pts.len() < 3 {
            continue;
        }
        let mut med = DVec3::ZERO;
        for k in 0..3 {
            buf.clear();
            buf.extend(pts.iter().map(|p| total_key(p[k])));
            med[k] = small_median_of_keys(&mut buf);
        }
        // Squared: the root is monotonic, so the median's root is the median distance (the
        // very value `distance` gives it), and one root is taken instead of one a sample.
        dists.extend(pts.iter().map(|p| total_key(p.distance_squared(med))));
    }
    let s = median_of_keys(&mut dists).sqrt();
    if s.is_finite() && s > 0.0 { s } else { 1.0 }
}

/// The median of `v` (reorders it); NaN for an empty slice.
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// An integer whose order is [`f64::total_cmp`]'s order of `x`; [`key_value`] undoes it.
/// Selecting among keys picks the very element (to the bit) that selecting among the floats
/// by `total_cmp` picks, with one integer comparison per step instead of two bit twiddles
/// and a comparison.
#[inline]
pub(crate) fn total_key(x: f64) -> i64 {
    let b = x.to_bits().cast_signed();
    b ^ ((b >> 63).cast_unsigned() >> 1).cast_signed()
}

/// The float whose [`total_key`] is `k`.
#[inline]
pub(crate) fn key_value(k: i64) -> f64 {
    f64::from_bits((k ^ ((k >> 63).cast_unsigned() >> 1).cast_signed()).cast_unsigned())
}

/// [`median`] of the floats whose [`total_key`]s are `v` (reorders it): the same element.
pub(crate) fn median_of_keys(v: &mut [i64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable(mid);
    key_value(*m)
}

/// [`median_of_keys`] of a few keys (a frame's sensors): sorted, which for so few is cheaper
/// than selecting; the median of a total order is one value either way.
fn small_median_of_keys(v: &mut [i64]) -> f64 {
    if v.len() > 32 {
        return median_of_keys(v);
    }
    v.sort_unstable();
    v.get(v.len() / 2).map_or(f64::NAN, |&k| key_value(k))
}

/// Puts every sensor in the hemisphere of the body as a whole: a sensor that started in the
/// other hemisphere (and so was repaired to the wrong one) is nearer the others negated.
/// Returns, per sensor, whether it was turned.
fn align_hemispheres(take: &mut CleanTake<'_>) -> Vec<bool> {
    let n = take.sensors();
    let mut turned = vec![false; n];
    let frames = spread_range(take.len, 60);
    // The cleaned positions at those frames, frame-major (`k * n + j`), gathered once: each
    // sensor's decision looks at every other sensor there.
    let m = frames.len();
    let mut ok = Vec::with_capacity(m * n);
    let mut pts = Vec::with_capacity(m * n);
    for &t in &frames {
        for j in 0..n {
            ok.push(take.valid(j, t));
            pts.push(take.position(j, t));
        }
    }
    for (i, turned) in turned.iter_mut().enumerate() {
        let (mut keep, mut flip) = (0usize, 0usize);
        for k in 0..m {
            // The votes left cannot change the outcome (`flip > keep`): it is decided.
            let left = m - k;
            if flip + left <= keep || flip > keep + left {
                break;
            }
            let row = k * n..(k + 1) * n;
            if !ok[row.start + i] {
                continue;
            }
            let p = pts[row.start + i];
            let others = pts[row.clone()]
                .iter()
                .zip(&ok[row])
                .enumerate()
                .filter(|&(j, (_, v))| j != i && *v)
                .map(|(_, (o, _))| *o);
            match nearer_negated(p, others) {
                Some(true) => flip += 1,
                Some(false) => keep += 1,
                None => {}
            }
        }
        if flip > keep {
            let len = take.len;
            for v in &mut take.negate[i * len..(i + 1) * len] {
                *v = !*v;
            }
            // The gathered positions follow (negation is exact).
            for k in 0..m {
                pts[k * n + i] = -pts[k * n + i];
            }
            *turned = true;
        }
    }
    turned
}

/// A sample's vote on its hemisphere, from the other sensors' positions at its frame:
/// `Some(true)` where the negated position is clearly nearer the body (its nearest other
/// sensor under half as far), `Some(false)` where it is not, `None` without another sensor.
/// Nearest-other distance is robust to the other sensors' own errors; only a clear case
/// counts, since near the transmitter both readings are near the body.
fn nearer_negated(p: DVec3, others: impl Iterator<Item = DVec3>) -> Option<bool> {
    let (mut near_p, mut near_m, mut any) = (f64::INFINITY, f64::INFINITY, false);
    for o in others {
        near_p = near_p.min(o.distance_squared(p));
        near_m = near_m.min(o.distance_squared(-p));
        any = true;
    }
    any.then_some(near_m < 0.25 * near_p)
}

/// Puts each run of a sensor's samples between two sign changes of its repair in the
/// hemisphere of the body, as [`align_hemispheres`] does for a sensor as a whole: a jump the
/// sweep took for a hemisphere flip that was none (a limb that jumps across the transmitter
/// in one frame: a glitch, or a hand swung past it at a low rate) negates the run after it,
/// and only the body can tell. Each run votes at up to 60 spread frames of its own; a run
/// that votes for the other sign by a majority is negated. Returns, per sensor, whether a
/// run was. A sensor whose valid samples all have one sign has one run, which
/// `align_hemispheres` has decided: it is passed over. Called before the repair counts are
/// updated for the alignment (they are the sweep's, which tell whether it negated any).
fn align_runs(take: &mut CleanTake<'_>) -> Vec<bool> {
    let (n, len) = (take.sensors(), take.len);
    let mut changed = vec![false; n];
    let mut bounds = Vec::new();
    for (i, changed) in changed.iter_mut().enumerate() {
        // The sweep negated no valid sample (its repair count, not yet updated for the
        // alignment): one sign, one run.
        if take.counts[i].flips_repaired == 0 {
            continue;
        }
        let row = i * len..(i + 1) * len;
        bounds.clear();
        bounds.push(0);
        let mut last = None;
        for t in 0..len {
            if take.valid[row.start + t] {
                let sign = take.negate[row.start + t];
                if last.is_some_and(|l| l != sign) {
                    bounds.push(t);
                }
                last = Some(sign);
            }
        }
        if bounds.len() < 2 {
            continue;
        }
        bounds.push(len);
        for w in bounds.windows(2) {
            let (r0, r1) = (w[0], w[1]);
            let (mut flip, mut keep) = (0usize, 0usize);
            for t in spread_range(r1 - r0, 60).into_iter().map(|k| r0 + k) {
                if !take.valid(i, t) {
                    continue;
                }
                let others = (0..n)
                    .filter(|&j| j != i && take.valid(j, t))
                    .map(|j| take.position(j, t));
                match nearer_negated(take.position(i, t), others) {
                    Some(true) => flip += 1,
                    Some(false) => keep += 1,
                    None => {}
                }
            }
            if flip > keep {
                for v in &mut take.negate[row.start + r0..row.start + r1] {
                    *v = !*v;
                }
                *changed = true;
            }
        }
    }
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use kokkaku_model::SourceFrame;

    fn rec(frames: usize) -> Recording {
        let mut r = Recording::new(SourceFrame::canonical());
        for k in 0..4i32 {
            let mut s = Sensor::new(format!("S{k}"), frames, true);
            for t in 0..frames {
                let a = t as f64 * 0.01;
                s.positions[t] = DVec3::new(
                    1.0 + 0.1 * f64::from(k) + 0.01 * a.sin(),
                    0.5 * f64::from(k),
                    0.3 + a.cos() * 0.01,
                );
                s.orientations.as_mut().unwrap()[t] = DQuat::from_rotation_y(a);
            }
            r.sensors.push(s);
        }
        r
    }

    #[test]
    fn zero_frozen_and_nan_samples_are_masked() {
        let mut r = rec(50);
        r.sensors[0].positions[10] = DVec3::ZERO;
        r.sensors[1].positions[20] = r.sensors[1].positions[19];
        r.sensors[1].orientations.as_mut().unwrap()[20] =
            r.sensors[1].orientations.as_ref().unwrap()[19];
        r.sensors[1].positions[21] = r.sensors[1].positions[19];
        r.sensors[1].orientations.as_mut().unwrap()[21] =
            r.sensors[1].orientations.as_ref().unwrap()[19];
        r.sensors[2].positions[30].x = f64::NAN;
        let c = clean(&r, None, Handedness::Right);
        assert_eq!(c.counts[0].zero_records, 1);
        assert!(!c.valid(0, 10));
        assert_eq!(c.counts[1].frozen, 2);
        assert!(c.valid(1, 19) && !c.valid(1, 20) && !c.valid(1, 21));
        assert_eq!(c.counts[2].nan, 1);
        assert_eq!(c.counts[3].valid, 50);
    }

    #[test]
    fn a_frozen_run_interrupted_by_zero_records_is_masked_whole() {
        // The tracker re-sends sample 19 at 20 and 21, sends zeros at 22 and 23, and sample 19
        // again at 24 and 25: the repeat after the zeros is as stale as the ones before.
        let mut r = rec(50);
        let (p, q) = (
            r.sensors[1].positions[19],
            r.sensors[1].orientations.as_ref().unwrap()[19],
        );
        for t in [20, 21, 24, 25] {
            r.sensors[1].positions[t] = p;
            r.sensors[1].orientations.as_mut().unwrap()[t] = q;
        }
        for t in [22, 23] {
            r.sensors[1].positions[t] = DVec3::ZERO;
            r.sensors[1].orientations.as_mut().unwrap()[t] = DQuat::IDENTITY;
        }
        let c = clean(&r, None, Handedness::Right);
        assert_eq!(c.counts[1].zero_records, 2);
        assert_eq!(c.counts[1].frozen, 4);
        assert!(c.valid(1, 19) && c.valid(1, 26));
        assert!((20..26).all(|t| !c.valid(1, t)));
        // A genuine sample after a dropout stays.
        assert_eq!(c.counts[0].valid, 50);
    }

    #[test]
    fn a_hemisphere_flip_is_repaired() {
        let mut r = rec(60);
        for t in 25..40 {
            r.sensors[2].positions[t] = -r.sensors[2].positions[t];
        }
        let c = clean(&r, None, Handedness::Right);
        assert_eq!(c.counts[2].flips_repaired, 15);
        for t in 0..60 {
            assert!(
                (c.position(2, t)
                    - r.sensors[2].positions[if (25..40).contains(&t) { 0 } else { t }])
                .x
                .abs()
                    < 0.1
            );
        }
    }

    #[test]
    fn a_sensor_starting_in_the_wrong_hemisphere_joins_the_body() {
        let mut r = rec(60);
        for t in 0..30 {
            r.sensors[1].positions[t] = -r.sensors[1].positions[t];
        }
        let c = clean(&r, None, Handedness::Right);
        assert!(c.position(1, 0).x > 0.0);
        assert!(c.position(1, 59).x > 0.0);
    }

    /// A hand that jumps across the transmitter in one frame (a glitch, or a fast swing at a
    /// low rate) makes the long step and short sum of a hemisphere flip; the body shows that
    /// both sides of the jump were right as read.
    #[test]
    fn a_jump_across_the_transmitter_that_is_no_flip_is_undone() {
        // A body walking along −z past the transmitter (the origin) 15 cm to its side, a
        // hand beside it passing through the transmitter's place: at frame 30 it jumps 16 cm,
        // from 8 cm behind the body to 8 cm ahead (z = +0.077 to −0.092), as a flip would.
        let frames = 90;
        let z = |t: usize| 0.28 - 0.007 * t as f64;
        let mut r = Recording::new(SourceFrame::canonical());
        for k in 0..4i32 {
            let mut s = Sensor::new(format!("B{k}"), frames, true);
            for t in 0..frames {
                let a = t as f64 * 0.05;
                s.positions[t] = DVec3::new(
                    -0.15 + 0.01 * a.sin(),
                    0.3 * f64::from(k) - 0.3,
                    z(t) - 0.08,
                );
                s.orientations.as_mut().unwrap()[t] = DQuat::from_rotation_y(a);
            }
            r.sensors.push(s);
        }
        let mut hand = Sensor::new("hand", frames, true);
        for t in 0..frames {
            let hz = if t < 30 { z(t) } else { z(t) - 0.162 };
            hand.positions[t] = DVec3::new(0.005, 0.005, hz);
            hand.orientations.as_mut().unwrap()[t] = DQuat::from_rotation_x(t as f64 * 0.02);
        }
        r.sensors.push(hand);
        let c = clean(&r, None, Handedness::Right);
        for t in 0..frames {
            assert!(c.valid(4, t), "frame {t}");
            assert_eq!(c.position(4, t), r.sensors[4].positions[t], "frame {t}");
        }
        assert_eq!(c.counts[4].flips_repaired, 0);
        // A real flip of the same hand as well, read negated for frames 75..83 (40 cm and more
        // from the transmitter, so the jumps show): every run is put right.
        let mut flipped = r.clone();
        for t in 75..83 {
            flipped.sensors[4].positions[t] = -flipped.sensors[4].positions[t];
        }
        let c = clean(&flipped, None, Handedness::Right);
        for t in 0..frames {
            assert_eq!(c.position(4, t), r.sensors[4].positions[t], "frame {t}");
        }
        assert_eq!(c.counts[4].flips_repaired, 8);
    }

    #[test]
    fn the_median_of_keys_is_the_median_to_the_bit() {
        let special = [
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            1.0,
            -1.0,
        ];
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        for len in 0..40 {
            let v: Vec<f64> = (0..len)
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    // Few distinct values, so that ties are common.
                    match seed % 4 {
                        0 => special[(seed >> 8) as usize % special.len()],
                        1 => ((seed >> 20) % 7) as f64 - 3.0,
                        _ => f64::from_bits(seed),
                    }
                })
                .collect();
            for &x in &v {
                assert_eq!(key_value(total_key(x)).to_bits(), x.to_bits());
                for &y in &v {
                    assert_eq!(total_key(x).cmp(&total_key(y)), x.total_cmp(&y));
                }
            }
            let mut keys: Vec<i64> = v.iter().map(|&x| total_key(x)).collect();
            let mut few = keys.clone();
            let mut plain = v.clone();
            let m = median(&mut plain).to_bits();
            assert_eq!(median_of_keys(&mut keys).to_bits(), m, "{v:?}");
            assert_eq!(small_median_of_keys(&mut few).to_bits(), m, "{v:?}");
            // The body scale's root of the median squared distance is the median of the
            // distances (each the root of its square): the root is monotonic.
            let squared: Vec<f64> = v.iter().map(|x| x * x).collect();
            let mut keys: Vec<i64> = squared.iter().map(|&d2| total_key(d2)).collect();
            let mut dist: Vec<f64> = squared.iter().map(|d2| d2.sqrt()).collect();
            assert_eq!(
                median_of_keys(&mut keys).sqrt().to_bits(),
                median(&mut dist).to_bits(),
                "{v:?}"
            );
        }
    }

    #[test]
    fn a_lone_spike_is_masked() {
        let mut r = rec(60);
        r.sensors[3].positions[33] += DVec3::new(0.5, 0.0, 0.0);
        let c = clean(&r, None, Handedness::Right);
        assert_eq!(c.counts[3].outliers_masked, 1);
        assert!(!c.valid(3, 33));
    }

    #[test]
    fn a_repeat_shared_by_three_sensors_stays_valid() {
        // Three sensors re-sending frame 19 at frame 20 is a body held still; one sensor
        // repeating alone at frame 30 is a dropout.
        let mut r = rec(50);
        for i in 0..3 {
            r.sensors[i].positions[20] = r.sensors[i].positions[19];
            let o = r.sensors[i].orientations.as_mut().unwrap();
            o[20] = o[19];
        }
        r.sensors[3].positions[30] = r.sensors[3].positions[29];
        let o = r.sensors[3].orientations.as_mut().unwrap();
        o[30] = o[29];
        let c = clean(&r, None, Handedness::Right);
        for i in 0..3 {
            assert_eq!(c.counts[i].frozen, 0, "sensor {i}");
            assert!(c.valid(i, 20));
            assert_eq!(c.counts[i].valid, 50);
        }
        assert_eq!(c.counts[3].frozen, 1);
        assert!(!c.valid(3, 30));
    }

    /// One artefact of each kind in the middle of a calm run of an 800-frame sensor: an
    /// infinite orientation at 100, a NaN position at 150, a zero record at 200, a reader-invalid
    /// sample at 250, a lone position spike at 300, and a hemisphere flip over 400..420.
    fn break_by_hand(s: &mut Sensor) {
        s.orientations.as_mut().unwrap()[100].z = f64::INFINITY;
        s.positions[150].y = f64::NAN;
        s.positions[200] = DVec3::ZERO;
        s.valid[250] = false;
        s.positions[300] += DVec3::new(0.5, 0.0, 0.0);
        for t in 400..420 {
            s.positions[t] = -s.positions[t];
        }
    }

    #[test]
    fn artefacts_inside_long_calm_runs_are_all_found() {
        // A long take, so that most samples go through the sweep's block path: each artefact
        // sits in the middle of a run of calm samples.
        let mut r = rec(800);
        let s = &mut r.sensors[1];
        break_by_hand(s);
        let o = s.orientations.as_mut().unwrap();
        o[500] = DQuat::from_rotation_x(2.0) * o[500];
        s.positions[600] = s.positions[599];
        o[600] = o[599];
        let c = clean(&r, None, Handedness::Right);
        let k = &c.counts[1];
        assert_eq!(
            (k.nan, k.zero_records, k.reader_invalid, k.frozen),
            (2, 1, 1, 1)
        );
        assert_eq!(k.outliers_masked, 2, "{k:?}");
        assert!(!c.valid(1, 300) && !c.valid(1, 500));
        assert_eq!(k.flips_repaired, 20);
        assert_eq!(k.valid, 800 - 7);
        assert!((c.position(1, 410) - r.sensors[1].positions[410]).length() > 1.0);
        for i in [0, 2, 3] {
            assert_eq!(c.counts[i].valid, 800);
        }
    }

    /// What a cleaning decided, to compare two of them.
    fn decisions(c: &CleanTake<'_>) -> (Vec<bool>, Vec<bool>, String, bool, u64) {
        (
            c.valid.clone(),
            c.negate.clone(),
            format!("{:?} {:?}", c.counts, c.warnings),
            c.samples_sound,
            c.scale.to_bits(),
        )
    }

    #[test]
    fn the_wide_kernel_cleans_as_the_baseline_does() {
        use kokkaku_synth::{Artefacts, Motion, TakeSpec, generate};
        // Takes full of what the sweep decides (dropouts, repeats, flips, noise), and one with
        // every kind of sample broken by hand; with and without orientations. On a processor
        // without AVX2 both sides are the baseline.
        let mut takes = Vec::new();
        for (seed, motion) in [
            (11, Motion::Kata),
            (12, Motion::WalkCircle),
            (13, Motion::BonOdori),
        ] {
            let mut spec = TakeSpec::new(motion, seed);
            spec.frames = 700;
            spec.artefacts = Artefacts {
                noise_mm: 2.0,
                angle_noise_deg: 0.5,
                dropouts: 8,
                frozen: 6,
                flips: 4,
                drift: 0.0,
            };
            takes.push(generate(&spec).recording);
        }
        let mut r = rec(800);
        let s = &mut r.sensors[2];
        break_by_hand(s);
        s.orientations.as_mut().unwrap()[130] *= 1.5;
        takes.push(r);
        let stripped: Vec<Recording> = takes
            .iter()
            .map(|r| {
                let mut r = r.clone();
                for s in &mut r.sensors {
                    s.orientations = None;
                }
                r
            })
            .collect();
        for r in takes.iter().chain(&stripped) {
            for hand in [Handedness::Right, Handedness::Left] {
                let plain = clean_using(r, None, hand, Kernel::Baseline);
                let wide = clean_using(r, None, hand, Kernel::detect());
                assert_eq!(decisions(&plain), decisions(&wide));
                assert!(plain.counts.iter().map(|c| c.valid).sum::<usize>() > 0);
            }
        }
    }

    #[test]
    fn mirroring_keeps_rotations_proper_and_consistent() {
        let m = DMat3::from_quat(DQuat::from_euler(glam::EulerRot::ZYX, 0.3, -0.7, 1.1));
        let mm = mirror_rotation(m);
        assert!((mm.determinant() - 1.0).abs() < 1e-12);
        let v = DVec3::new(0.2, 0.5, -0.4);
        let flip = |v: DVec3| DVec3::new(-v.x, v.y, v.z);
        assert!((mm * flip(v) - flip(m * v)).length() < 1e-12);
    }
}
