//! The up axis, from the labelled head and feet.
//!
//! Input: a cleaned take, the head and feet sensors, frames to look at, the forced axis if
//! any. Output: the signed axis of the recording's canonical frame that is up, its margin, the
//! upright frames, and whether the positions must be point-reflected (the body is upside down
//! along the declared up: the take started in the other hemisphere of the transmitter).
//!
//! Candidates are ±x, ±y, ±z. A frame votes for the axis nearest the direction from the feet
//! to the head, if that direction is within about 37° of it (a performer lying down or bowing
//! votes for nothing useful, so the standing frames decide). Where the vote is close, the axis
//! along which the lowest sensor stays at the most constant height (the floor) wins.

use glam::DVec3;
use kokkaku_model::{Axis, SignedAxis};

use crate::clean::{CleanTake, key_value, total_key};

/// The decision on the up axis.
#[derive(Clone, Debug, PartialEq)]
pub struct UpDecision {
    /// The axis that is up (after reflection, if any).
    pub axis: SignedAxis,
    /// 0 (a tie) to 1 (no contest).
    pub margin: f64,
    /// View frames where the body is upright along `axis`.
    pub upright: Vec<usize>,
    /// Votes and floor spread per candidate axis, for the trace.
    pub note: String,
    /// The whole take must be point-reflected (`-y` won against the declared `+y`, or the
    /// body is upside down along a forced axis).
    pub reflect: bool,
}

/// Decides the up axis; `forced` is the user's `--up`, `None` for auto (prior `+y`).
pub fn decide_up(
    take: &CleanTake<'_>,
    head: usize,
    feet: [usize; 2],
    frames: &[usize],
    forced: Option<SignedAxis>,
) -> UpDecision {
    // The three sensors' rows looked up once, not per frame.
    let (th, tf0, tf1) = (take.track(head), take.track(feet[0]), take.track(feet[1]));
    let dirs: Vec<(usize, DVec3)> = frames
        .iter()
        .filter(|&&t| th.valid(t) && tf0.valid(t) && tf1.valid(t))
        .filter_map(|&t| {
            let v = th.position(t) - 0.5 * (tf0.position(t) + tf1.position(t));
            (v.length() > 1e-9).then(|| (t, v.normalize()))
        })
        .collect();
    let votes = |a: SignedAxis| dirs.iter().filter(|(_, d)| d.dot(a.unit()) > 0.8).count();
    let total = dirs.len().max(1) as f64;
    let upright = |a: SignedAxis| {
        dirs.iter()
            .filter(|(_, d)| d.dot(a.unit()) > 0.8)
            .map(|(t, _)| *t)
            .collect::<Vec<_>>()
    };
    let plus_y = SignedAxis::new(Axis::Y, false);
    if let Some(a) = forced {
        let (up, down) = (votes(a), votes(a.flipped()));
        let reflect = down > up;
        let axis = a;
        let upright = upright(if reflect { a.flipped() } else { a });
        return UpDecision {
            axis,
            margin: (up.abs_diff(down)) as f64 / total,
            upright,
            note: format!("forced {a}: {up} frames upright, {down} upside down"),
            reflect,
        };
    }
    let floors = take.floors(frames, || floor_spreads(take, frames));
    let mut ranked: Vec<(usize, f64, SignedAxis)> = SignedAxis::ALL
        .into_iter()
        .zip(floors)
        .map(|(a, f)| (votes(a), f, a))
        .collect();
    // Most votes first; the prior +y wins exact ties, then the steadier floor.
    ranked.sort_by(|x, y| {
        y.0.cmp(&x.0)
            .then((y.2 == plus_y).cmp(&(x.2 == plus_y)))
            .then(x.1.total_cmp(&y.1))
    });
    // Of the axes a good share of frames stand upright along, the floor decides: along the
    // true up the lowest sensor stays at the floor whether the performer stands, sits or lies,
    // along any other axis it wanders with the body. A take that lies down most of the time
    // outvotes its upright start, but not its floor.
    let contenders: Vec<(usize, f64, SignedAxis)> = ranked
        .iter()
        .copied()
        .filter(|r| r.0 as f64 >= 0.2 * total)
        .collect();
    let (best, second) = if contenders.len() >= 2 {
        let mut c = contenders.clone();
        c.sort_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)));
        // A floor that is not clearly steadier leaves the vote to decide.
        if c[0].1 < 0.6 * c[1].1 {
            (c[0], c[1])
        } else {
            (ranked[0], ranked[1])
        }
    } else {
        (ranked[0], ranked[1])
    };
    let margin = if best.0 == 0 {
        0.0
    } else {
        (1.0 - second.0 as f64 / best.0.max(1) as f64)
            .clamp(0.0, 1.0)
            .max(if second.1 > 0.0 {
                (1.0 - best.1 / second.1).clamp(0.0, 1.0)
            } else {
                0.0
            })
    };
    let reflect = best.2 == plus_y.flipped();
    let note = ranked
        .iter()
        .map(|(v, f, a)| format!("{a}: {v} votes, floor {f:.3}"))
        .collect::<Vec<_>>()
        .join("; ");
    UpDecision {
        note,
        axis: if reflect { plus_y } else { best.2 },
        margin,
        upright: upright(best.2),
        reflect,
    }
}

/// The up decisions one labelling asks for, kept by head and feet, with the mean heights in
/// each one's upright frames: the robust method weighs the same plan's up several times (the
/// reflection test, the tie-break, the height check, the final decision), over the same
/// frames of the same take, and every answer is a pure function of those. Each is computed
/// as [`decide_up`] and `stats::mean_heights` compute it, once.
pub(crate) struct UpMemo<'t, 'a> {
    take: &'t CleanTake<'a>,
    frames: &'t [usize],
    forced: Option<SignedAxis>,
    kept: std::cell::RefCell<Vec<([usize; 3], std::rc::Rc<Upright>)>>,
}

/// One kept up decision and, once asked for, the mean heights (unsigned, along its axis) in
/// its upright frames.
pub(crate) struct Upright {
    pub(crate) up: UpDecision,
    heights: std::cell::OnceCell<Vec<f64>>,
}

impl<'t, 'a> UpMemo<'t, 'a> {
    /// A memo for `take`, deciding over `frames` with the user's `forced` axis.
    pub(crate) fn new(
        take: &'t CleanTake<'a>,
        frames: &'t [usize],
        forced: Option<SignedAxis>,
    ) -> Self {
        UpMemo {
            take,
            frames,
            forced,
            kept: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// [`decide_up`] for this head and these feet.
    pub(crate) fn get(&self, head: usize, feet: [usize; 2]) -> std::rc::Rc<Upright> {
        let key = [head, feet[0], feet[1]];
        if let Some((_, u)) = self.kept.borrow().iter().find(|(k, _)| *k == key) {
            return u.clone();
        }
        let up = decide_up(self.take, head, feet, self.frames, self.forced);
        let u = std::rc::Rc::new(Upright {
            up,
            heights: std::cell::OnceCell::new(),
        });
        self.kept.borrow_mut().push((key, u.clone()));
        u
    }

    /// `stats::mean_heights` along the decision's axis over its upright frames.
    pub(crate) fn heights<'u>(&self, u: &'u Upright) -> &'u [f64] {
        u.heights.get_or_init(|| {
            crate::stats::mean_heights(self.take, u.up.axis.unit(), Some(&u.up.upright))
        })
    }
}

/// Spread (10th to 90th percentile, relative to the body scale) of the lowest valid sensor's
/// height along each of [`SignedAxis::ALL`] over the frames: small for the true up (the
/// floor). One pass: the lowest along −x is minus the highest along +x.
fn floor_spreads(take: &CleanTake<'_>, frames: &[usize]) -> [f64; 6] {
    let n = take.sensors();
    let m = frames.len();
    // Each frame's lowest and highest valid position, sensor after sensor as before but
    // sensors outside: one sensor's rows are looked up once, its frames read in order.
    let mut lo = vec![DVec3::splat(f64::INFINITY); m];
    let mut hi = vec![DVec3::splat(f64::NEG_INFINITY); m];
    let mut count = vec![0usize; m];
    for i in 0..n {
        let track = take.track(i);
        for (f, &t) in frames.iter().enumerate() {
            if track.valid(t) {
                let p = track.position(t);
                lo[f] = lo[f].min(p);
                hi[f] = hi[f].max(p);
                count[f] += 1;
            }
        }
    }
    // As `total_key`s: only two order statistics of each are asked for.
    let mut lows: [Vec<i64>; 6] = std::array::from_fn(|_| Vec::with_capacity(m));
    for f in 0..m {
        if count[f] * 10 < n * 8 {
            continue;
        }
        for k in 0..3 {
            lows[2 * k].push(total_key(lo[f][k]));
            lows[2 * k + 1].push(total_key(-hi[f][k]));
        }
    }
    let mut out = [f64::INFINITY; 6];
    for (o, l) in out.iter_mut().zip(lows.iter_mut()) {
        if l.len() >= 4 {
            // Two order statistics, not a sort: the same elements a sort would put there.
            let rank = |f: f64| ((l.len() - 1) as f64 * f) as usize;
            let (lo, hi) = (rank(0.1), rank(0.9));
            let (below, q90, _) = l.select_nth_unstable(hi);
            let q90 = key_value(*q90);
            let q10 = if lo == hi {
                q90
            } else {
                key_value(*below.select_nth_unstable(lo).1)
            };
            *o = (q90 - q10) / take.scale();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Handedness;
    use crate::clean::{clean, spread_range};
    use kokkaku_synth::{Motion, TakeSpec, generate};

    fn bits(v: [f64; 6]) -> [u64; 6] {
        v.map(f64::to_bits)
    }

    #[test]
    fn kept_floor_spreads_are_those_of_the_frames_and_reflection_asked_for() {
        let mut spec = TakeSpec::new(Motion::WalkCircle, 7);
        spec.frames = 400;
        let rec = generate(&spec).recording;
        let mut take = clean(&rec, None, Handedness::Right);
        let all = spread_range(take.frames(), 300);
        let few = spread_range(take.frames(), 40);
        let direct = floor_spreads(&take, &all);
        // The true up (+y) has the steadiest floor of a walk.
        assert!(direct[2] < direct[0] && direct[2] < direct[4], "{direct:?}");
        assert_eq!(
            bits(take.floors(&all, || floor_spreads(&take, &all))),
            bits(direct)
        );
        // Kept now: a second request does not compute.
        assert_eq!(bits(take.floors(&all, || unreachable!())), bits(direct));
        // Other frames, or the take reflected, are computed afresh.
        assert_eq!(
            bits(take.floors(&few, || floor_spreads(&take, &few))),
            bits(floor_spreads(&take, &few))
        );
        take.set_reflected(true);
        let reflected = floor_spreads(&take, &all);
        assert_ne!(bits(reflected), bits(direct));
        assert_eq!(
            bits(take.floors(&all, || floor_spreads(&take, &all))),
            bits(reflected)
        );
    }
}
