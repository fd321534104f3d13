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

    /// Whether the whole take was point-reflected back into the body's hemisphere.
    pub fn reflected(&self) -> bool {
        self.reflected
    }

    /// Point-reflects every position (the take started in the wrong hemisphere of the
    /// transmitter; only the declared up can tell, see `labelling.md`).
    pub fn set_reflected(&mut self, reflected: bool) {
        self.reflected = reflected;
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
        let good: Vec<usize> = (0..self.len)
            .filter(|&t| (0..n).filter(|&i| self.valid(i, t)).count() >= need)
            .collect();
        spread(&good, max)
    }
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
/// orientation, about 4 MB) do not stay in cache between whole-take passes, while one
/// sensor's do. So the body scale comes first from a few spread frames (with the validity
/// rules applied locally there), then each sensor is cleaned start to finish: dropouts, flips
/// and the step sample in one sweep, lone spikes in a second sweep over the same, still cached
/// samples. Exact repeats are found first (equality only, cheap), since whether a repeat is a
/// dropout depends on the other sensors; the hemisphere alignment looks at a few frames at
/// the end.
pub fn clean(
    recording: &Recording,
    frames: Option<Range<usize>>,
    handedness: Handedness,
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
    };
    // Exact repeats of the previous record first (a cheap pass: equality only). Sensors that
    // repeat at the same frame, three or more at once, are a body held still in noise-free
    // data, not dropouts (a tracker drops one sensor at a time, and real data always jitter):
    // those repeats stay valid.
    let repeats: Vec<Vec<usize>> = recording
        .sensors
        .iter()
        .map(|s| repeated_samples(s, start, len))
        .collect();
    let mut at_once = vec![0u8; len];
    for r in &repeats {
        for &t in r {
            at_once[t] = at_once[t].saturating_add(1);
        }
    }
    let mut spikes: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        sweep(&mut take, i, &repeats[i], &at_once, &mut spikes[i]);
    }
    // The alignment looks at the samples as they were before spike masking.
    set_samples(&mut take, &spikes, true);
    let turned = align_hemispheres(&mut take);
    set_samples(&mut take, &spikes, false);
    for (c, turned) in take.counts.iter_mut().zip(turned) {
        if turned {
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

/// Whether a sample passes the reader's mark, finiteness and the zero-record test; counts the
/// reason when it does not.
#[inline]
fn plain(s: &Sensor, t: usize, c: Option<&mut CleaningCounts>) -> bool {
    let p = s.positions[t];
    let (bad, what) = if !s.valid[t] {
        (true, 0)
    } else if !p.is_finite() || s.orientations.as_ref().is_some_and(|o| !finite_quat(o[t])) {
        (true, 1)
    } else if p == DVec3::ZERO {
        (true, 2)
    } else {
        (false, 3)
    };
    if let Some(c) = c {
        match what {
            0 => c.reader_invalid += 1,
            1 => c.nan += 1,
            2 => c.zero_records += 1,
            _ => {}
        }
    }
    !bad
}

/// The view frames of a sensor's plain samples that exactly repeat the previous record: the
/// tracker re-sent stale data. The first sample of a run is genuine and stays; the whole run
/// goes, each repeat equalling its predecessor.
fn repeated_samples(s: &Sensor, start: usize, len: usize) -> Vec<usize> {
    let pos = &s.positions[start..start + len];
    let mut out = Vec::new();
    for t in 1..len {
        if pos[t - 1] == pos[t] && repeats(s, start, start + t) && plain(s, start + t, None) {
            out.push(t);
        }
    }
    out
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

/// Cleans sensor `i` start to finish, given its exact repeats (`repeats`, sorted) and how
/// many sensors repeat at each frame: marks reader-invalid, non-finite, zero and frozen
/// samples invalid, repairs hemisphere flips, then masks lone spikes (listed in `spikes`);
/// writes the sensor's counts.
fn sweep(
    take: &mut CleanTake<'_>,
    i: usize,
    repeats: &[usize],
    at_once: &[u8],
    spikes: &mut Vec<usize>,
) {
    let (len, start) = (take.len, take.start);
    let sensor = &take.rec.sensors[i];
    let raw = &sensor.positions[start..start + len];
    let valid = &mut take.valid[i * len..(i + 1) * len];
    let negate = &mut take.negate[i * len..(i + 1) * len];
    let mut c = CleaningCounts::default();
    let jump2 = (0.2 * take.scale).powi(2);
    let read_ok = &sensor.valid[start..start + len];
    let ori = sensor.orientations.as_ref().map(|o| &o[start..start + len]);
    let mut repeats = repeats.iter().copied().peekable();
    // Flip repair: a sign jump (all three coordinates negated about the transmitter, a jump
    // longer than `jump`) between consecutive valid samples; the samples after each odd jump
    // are negated, so the sensor stays in the hemisphere it started in.
    let mut flipped = false;
    // The previous valid sample: its raw position and whether it was negated.
    let mut prev: Option<(DVec3, bool)> = None;
    // The typical step, from every eighth pair of consecutive valid samples (flip-repaired).
    let mut steps = Vec::with_capacity(len / 8 + 1);
    let mut count = 0usize;
    for t in 0..len {
        let p = raw[t];
        if !read_ok[t] {
            c.reader_invalid += 1;
            continue;
        }
        if !p.is_finite() || ori.is_some_and(|o| !finite_quat(o[t])) {
            c.nan += 1;
            continue;
        }
        if p == DVec3::ZERO {
            c.zero_records += 1;
            continue;
        }
        if repeats.peek() == Some(&t) {
            repeats.next();
            if at_once[t] < 3 {
                c.frozen += 1;
                continue;
            }
        }
        valid[t] = true;
        if let Some((s, was_flipped)) = prev {
            let step2 = p.distance_squared(s);
            // p ≈ −s: the sum is short compared with the jump. A sensor that really moves
            // fast near the transmitter also makes a short sum, hence the jump threshold.
            // (Squared: no root per sample.)
            if step2 > jump2 && (p + s).length_squared() < 0.35 * 0.35 * step2 {
                flipped = !flipped;
            }
            if count.is_multiple_of(8) {
                // The step between the flip-repaired positions.
                steps.push(if was_flipped == flipped {
                    step2
                } else {
                    (p + s).length_squared()
                });
            }
        }
        negate[t] = flipped;
        prev = Some((p, flipped));
        count += 1;
    }
    let mut kept = count;
    if count >= 5 {
        let med = median(&mut steps).sqrt();
        let tau = (0.1 * take.scale).max(8.0 * med);
        let masked = mask_spikes(raw, sensor, start, valid, negate, tau, spikes);
        kept -= masked;
        c.outliers_masked = masked;
    }
    c.valid = kept;
    c.flips_repaired = (0..len).filter(|&t| negate[t] && valid[t]).count();
    take.counts[i] = c;
}

/// Masks lone spikes: a valid sample far (over `tau`) from both valid neighbours that agree
/// with each other, or turned far from both in orientation. Returns the number masked.
fn mask_spikes(
    raw: &[DVec3],
    sensor: &Sensor,
    start: usize,
    valid: &mut [bool],
    negate: &[bool],
    tau: f64,
    spikes: &mut Vec<usize>,
) -> usize {
    let len = raw.len();
    let tau2 = tau * tau;
    let ori = sensor.orientations.as_ref().map(|o| &o[start..start + len]);
    // |q₁·q₂| = cos(angle / 2): an angle over 0.6 rad is a dot under cos 0.3. Only then is
    // the angle itself worth an acos.
    let cos_min = 0.3f64.cos();
    let ang = |x: DQuat, y: DQuat| 2.0 * x.dot(y).abs().min(1.0).acos();
    let before = spikes.len();
    // The last three valid samples: frame, flip-repaired position, orientation. A masked
    // sample stays in the window (the decision is on the samples as they came).
    // Carried from the previous step: a-b distance² and |qa·qb|, so each sample costs one
    // distance and one dot until both neighbours are far (rare).
    let (mut pa, mut qa) = (DVec3::ZERO, DQuat::IDENTITY);
    let (mut b, mut pb, mut qb) = (0usize, DVec3::ZERO, DQuat::IDENTITY);
    let (mut d1, mut c1) = (0.0f64, 1.0f64);
    let mut filled = 0usize;
    for t in 0..len {
        if !valid[t] {
            continue;
        }
        let pc = if negate[t] { -raw[t] } else { raw[t] };
        let qc = ori.map_or(DQuat::IDENTITY, |o| o[t]);
        let d2 = pb.distance_squared(pc);
        let c2 = qb.dot(qc).abs();
        filled += 1;
        if filled >= 3 {
            let m2 = d1.min(d2);
            // Far from both neighbours (m > τ) that agree with each other (d₀ < m / 2).
            let mut spike = m2 > tau2 && pa.distance_squared(pc) < 0.25 * m2;
            if !spike && ori.is_some() && c1.max(c2) < cos_min {
                let m = ang(qa, qb).min(ang(qb, qc));
                spike = m > 0.6 && ang(qa, qc) < 0.5 * m;
            }
            if spike {
                spikes.push(b);
            }
        }
        (pa, qa) = (pb, qb);
        (b, pb, qb) = (t, pc, qc);
        (d1, c1) = (d2, c2);
    }
    for &t in &spikes[before..] {
        valid[t] = false;
    }
    spikes.len() - before
}

/// Median distance of a valid sensor from the coordinate-wise median of the valid sensors,
/// over a few spread frames: robust to flipped and dropped samples. Validity is decided
/// locally at those frames by the same rules as the sweep (a repeat of the previous record is
/// a dropout unless three or more sensors repeat at once), so the scale is known before any
/// sensor is cleaned.
fn body_scale(rec: &Recording, start: usize, len: usize) -> f64 {
    let n = rec.sensors.len();
    let frames = spread(&(0..len).collect::<Vec<_>>(), 64);
    let mut dists = Vec::with_capacity(frames.len() * n);
    let mut buf: Vec<f64> = Vec::with_capacity(n);
    let mut pts: Vec<DVec3> = Vec::with_capacity(n);
    let mut state: Vec<(bool, bool)> = Vec::with_capacity(n);
    for t in frames {
        let t = start + t;
        state.clear();
        state.extend(rec.sensors.iter().map(|s| {
            let ok = plain(s, t, None);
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
            buf.extend(pts.iter().map(|p| p[k]));
            med[k] = median(&mut buf);
        }
        dists.extend(pts.iter().map(|p| p.distance(med)));
    }
    let s = median(&mut dists);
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

/// Puts every sensor in the hemisphere of the body as a whole: a sensor that started in the
/// other hemisphere (and so was repaired to the wrong one) is nearer the others negated.
/// Returns, per sensor, whether it was turned.
fn align_hemispheres(take: &mut CleanTake<'_>) -> Vec<bool> {
    let n = take.sensors();
    let mut turned = vec![false; n];
    let frames = spread(&(0..take.len).collect::<Vec<_>>(), 60);
    let mut others: Vec<DVec3> = Vec::with_capacity(n);
    for (i, turned) in turned.iter_mut().enumerate() {
        let (mut keep, mut flip) = (0usize, 0usize);
        for &t in &frames {
            if !take.valid(i, t) {
                continue;
            }
            others.clear();
            others.extend(
                (0..n)
                    .filter(|&j| j != i && take.valid(j, t))
                    .map(|j| take.position(j, t)),
            );
            if others.is_empty() {
                continue;
            }
            let p = take.position(i, t);
            // Nearest-other distance is robust to the other sensors' own errors.
            let near = |q: DVec3| {
                others
                    .iter()
                    .map(|o| o.distance_squared(q))
                    .fold(f64::INFINITY, f64::min)
            };
            // Only a clear case counts: near the transmitter both readings are near the body.
            if near(-p) < 0.25 * near(p) {
                flip += 1;
            } else {
                keep += 1;
            }
        }
        if flip > keep {
            let len = take.len;
            for v in &mut take.negate[i * len..(i + 1) * len] {
                *v = !*v;
            }
            *turned = true;
        }
    }
    turned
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

    #[test]
    fn a_lone_spike_is_masked() {
        let mut r = rec(60);
        r.sensors[3].positions[33] += DVec3::new(0.5, 0.0, 0.0);
        let c = clean(&r, None, Handedness::Right);
        assert_eq!(c.counts[3].outliers_masked, 1);
        assert!(!c.valid(3, 33));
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
