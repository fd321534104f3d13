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

use crate::clean::CleanTake;

/// The decision on the up axis.
#[derive(Clone, Debug, PartialEq)]
pub struct UpDecision {
    /// The axis that is up (after reflection, if any).
    pub axis: SignedAxis,
    /// 0 (a tie) to 1 (no contest).
    pub margin: f64,
    /// View frames where the body is upright along `axis`.
    pub upright: Vec<usize>,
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
    let dirs: Vec<(usize, DVec3)> = frames
        .iter()
        .filter(|&&t| take.valid(head, t) && take.valid(feet[0], t) && take.valid(feet[1], t))
        .filter_map(|&t| {
            let v = take.position(head, t) - 0.5 * (take.position(feet[0], t) + take.position(feet[1], t));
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
            reflect,
        };
    }
    let mut ranked: Vec<(usize, f64, SignedAxis)> = SignedAxis::ALL
        .into_iter()
        .map(|a| (votes(a), floor_spread(take, frames, a), a))
        .collect();
    // Most votes first; the prior +y wins exact ties, then the steadier floor.
    ranked.sort_by(|x, y| {
        y.0.cmp(&x.0)
            .then((y.2 == plus_y).cmp(&(x.2 == plus_y)))
            .then(x.1.total_cmp(&y.1))
    });
    let (mut best, mut second) = (ranked[0], ranked[1]);
    // A close vote (a take that lies down half the time): the floor decides.
    if second.0 * 10 >= best.0 * 7 && second.1 < best.1 && second.2 != best.2.flipped() {
        std::mem::swap(&mut best, &mut second);
    }
    let margin = if best.0 == 0 {
        0.0
    } else {
        (best.0 as f64 - second.0 as f64).max(0.0) / best.0 as f64
    };
    let reflect = best.2 == plus_y.flipped();
    UpDecision {
        axis: if reflect { plus_y } else { best.2 },
        margin,
        upright: upright(best.2),
        reflect,
    }
}

/// Spread (interquartile range, relative to the body scale) of the lowest valid sensor's
/// height along `a` over the frames: small for the true up (the floor).
fn floor_spread(take: &CleanTake<'_>, frames: &[usize], a: SignedAxis) -> f64 {
    let u = a.unit();
    let mut lows: Vec<f64> = frames
        .iter()
        .filter_map(|&t| {
            (0..take.sensors())
                .filter(|&i| take.valid(i, t))
                .map(|i| take.position(i, t).dot(u))
                .min_by(f64::total_cmp)
        })
        .collect();
    if lows.len() < 4 {
        return f64::INFINITY;
    }
    lows.sort_by(f64::total_cmp);
    let q = |f: f64| lows[((lows.len() - 1) as f64 * f) as usize];
    (q(0.9) - q(0.1)) / take.scale()
}
