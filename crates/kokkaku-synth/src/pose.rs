//! A pose: the performer's joint angles (degrees) and root placement, as a flat vector so
//! that motions can blend key poses by plain interpolation.

/// Indices into [`Pose::v`].
pub mod idx {
    /// Root, stage x (metres, in the motion's own frame: +z is the initial facing).
    pub const ROOT_X: usize = 0;
    /// Root, stage z (metres).
    pub const ROOT_Z: usize = 1;
    /// Heading about up, degrees; 0 faces the motion frame's +z, 90 its +x.
    pub const HEADING: usize = 2;
    /// Root pitch, degrees; positive leans forward, −90 lies on the back.
    pub const PITCH: usize = 3;
    /// Root roll, degrees.
    pub const ROLL: usize = 4;
    /// Trunk flexion (forward bend), degrees.
    pub const SPINE_FLEX: usize = 5;
    /// Trunk side bend, degrees.
    pub const SPINE_BEND: usize = 6;
    /// Trunk twist, degrees.
    pub const SPINE_TWIST: usize = 7;
    /// Head nod forward, degrees.
    pub const NECK_FLEX: usize = 8;
    /// Head turn, degrees.
    pub const NECK_TWIST: usize = 9;
    /// First per-side index; see [`side`].
    pub const SIDES: usize = 10;
    /// Per-side offsets, added to [`side`]`(s)`.
    pub const SH_FLEX: usize = 0;
    /// Shoulder abduction (arm out to the side).
    pub const SH_ABD: usize = 1;
    /// Shoulder horizontal adduction (arm towards the midline).
    pub const SH_HORIZ: usize = 2;
    /// Shoulder internal rotation.
    pub const SH_TWIST: usize = 3;
    /// Elbow flexion.
    pub const ELBOW: usize = 4;
    /// Wrist flexion.
    pub const WRIST: usize = 5;
    /// Hip flexion (thigh forward).
    pub const HIP_FLEX: usize = 6;
    /// Hip abduction.
    pub const HIP_ABD: usize = 7;
    /// Hip internal rotation.
    pub const HIP_ROT: usize = 8;
    /// Knee flexion.
    pub const KNEE: usize = 9;
    /// Ankle dorsiflexion (toes up).
    pub const ANKLE: usize = 10;
    /// Wrist deviation (the hand tilted about the forearm's forward axis).
    pub const WRIST_DEV: usize = 11;
    /// Forearm pronation (rotation about the forearm's long axis, through the elbow).
    pub const PRONATION: usize = 12;
    /// Ankle inversion (the sole turned towards the midline, about the foot's forward axis).
    pub const ANKLE_INV: usize = 13;
    /// Number of per-side values.
    pub const PER_SIDE: usize = 14;
    /// Length of the pose vector.
    pub const LEN: usize = SIDES + 2 * PER_SIDE;

    /// First index of side `s` (0 left, 1 right).
    pub const fn side(s: usize) -> usize {
        SIDES + s * PER_SIDE
    }
}

/// Joint angles and root placement; all zero is standing upright, arms hanging, facing +z.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// The values, indexed by [`idx`].
    pub v: [f64; idx::LEN],
}

impl Default for Pose {
    fn default() -> Self {
        Pose { v: [0.0; idx::LEN] }
    }
}

impl Pose {
    /// Value at `i` for side `s` (0 left, 1 right).
    pub fn get(&self, s: usize, i: usize) -> f64 {
        self.v[idx::side(s) + i]
    }

    /// Sets value `i` of side `s`.
    pub fn set(&mut self, s: usize, i: usize, x: f64) {
        self.v[idx::side(s) + i] = x;
    }

    /// Sets value `i` of both sides.
    pub fn set_both(&mut self, i: usize, x: f64) {
        self.set(0, i, x);
        self.set(1, i, x);
    }

    /// The pose a fraction `t` (0..1) of the way from `self` to `other`.
    #[must_use]
    pub fn lerp(&self, other: &Pose, t: f64) -> Pose {
        let mut v = self.v;
        for (a, b) in v.iter_mut().zip(other.v) {
            *a += (b - *a) * t;
        }
        Pose { v }
    }

    /// The pose with the two sides exchanged (a mirrored key pose for the other hand).
    #[must_use]
    pub fn swapped_sides(&self) -> Pose {
        let mut p = self.clone();
        for i in 0..idx::PER_SIDE {
            p.set(0, i, self.get(1, i));
            p.set(1, i, self.get(0, i));
        }
        p
    }
}

/// Smooth 0→1 ease (zero velocity at both ends), clamped.
pub(crate) fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A pose at time `t` from key poses at increasing times, eased between neighbours and held
/// before the first and after the last.
pub(crate) fn keyed(keys: &[(f64, Pose)], t: f64) -> Pose {
    let Some(first) = keys.first() else {
        return Pose::default();
    };
    if t <= first.0 {
        return first.1.clone();
    }
    for w in keys.windows(2) {
        let ((t0, p0), (t1, p1)) = (&w[0], &w[1]);
        if t <= *t1 {
            let span = (t1 - t0).max(1e-9);
            return p0.lerp(p1, smoothstep((t - t0) / span));
        }
    }
    keys[keys.len() - 1].1.clone()
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are set and read back
mod tests {
    use super::*;

    #[test]
    fn keyed_holds_ends_and_eases_between() {
        let mut a = Pose::default();
        a.v[idx::HEADING] = 0.0;
        let mut b = a.clone();
        b.v[idx::HEADING] = 90.0;
        let keys = [(1.0, a), (3.0, b)];
        assert_eq!(keyed(&keys, 0.0).v[idx::HEADING], 0.0);
        assert!((keyed(&keys, 2.0).v[idx::HEADING] - 45.0).abs() < 1e-12);
        assert_eq!(keyed(&keys, 9.0).v[idx::HEADING], 90.0);
    }

    #[test]
    fn swapping_sides_twice_is_identity() {
        let mut p = Pose::default();
        p.set(0, idx::ELBOW, 30.0);
        let q = p.swapped_sides();
        assert_eq!(q.get(1, idx::ELBOW), 30.0);
        assert_eq!(q.get(0, idx::ELBOW), 0.0);
        assert_eq!(q.swapped_sides(), p);
    }
}
