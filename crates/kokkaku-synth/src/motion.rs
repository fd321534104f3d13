//! The motions: joint-angle curves over time, each a function of the take's duration and a
//! seeded style (amplitudes, tempo), so that every seed gives a slightly different performer.
//!
//! Paths are given in the motion's own stage frame: metres, origin at the stage centre, the
//! performer's initial facing +z. [`crate::generate`] places that frame in front of the
//! transmitter and turns it to the take's initial heading.

use std::f64::consts::TAU;

use crate::pose::{Pose, idx, keyed, smoothstep};
use crate::rng::Rng;

/// What the performer does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Motion {
    /// A bon-odori-like circle dance: slow steps round a circle, arms raised above the head,
    /// clapping in front of the chest.
    BonOdori,
    /// A karate kata: front stances, punches with the other hand pulled back to the hip,
    /// down, rising and outside blocks, a front kick, turns of 90°, 180° and 270°.
    Kata,
    /// Walking back and forth along a 1.6 m line, with 180° turns at the ends.
    WalkBackForth,
    /// Walking round a circle of radius 1.1 m.
    WalkCircle,
    /// Stepping in place while turning through every heading (at least 1¼ turns).
    TurnInPlace,
    /// Standing with little motion: sway, breathing, looking around.
    Idle,
    /// Starting upright, squatting, sitting on the floor, then lying on the back.
    LieDown,
    /// Walking back and forth slowly with the arms folded behind the back.
    ArmsBehind,
}

impl Motion {
    /// Every motion.
    pub const ALL: [Motion; 8] = [
        Motion::BonOdori,
        Motion::Kata,
        Motion::WalkBackForth,
        Motion::WalkCircle,
        Motion::TurnInPlace,
        Motion::Idle,
        Motion::LieDown,
        Motion::ArmsBehind,
    ];

    /// The kebab-case name used in fixture names (`bon-odori`, `walk-back-forth`).
    pub fn slug(self) -> &'static str {
        match self {
            Motion::BonOdori => "bon-odori",
            Motion::Kata => "kata",
            Motion::WalkBackForth => "walk-back-forth",
            Motion::WalkCircle => "walk-circle",
            Motion::TurnInPlace => "turn-in-place",
            Motion::Idle => "idle",
            Motion::LieDown => "lie-down",
            Motion::ArmsBehind => "arms-behind",
        }
    }

    /// Where the stage centre (the origin of the motion's paths) stands relative to the
    /// transmitter by default: canonical (x, z), metres. Chosen so that the performer stays
    /// 0.2–2.2 m from the transmitter, within a magnetic tracker's range: circles go round it,
    /// the walking line passes beside it, everything else stands in front of it (+z).
    pub fn placement(self) -> (f64, f64) {
        match self {
            Motion::BonOdori | Motion::WalkCircle => (0.0, 0.0),
            Motion::WalkBackForth | Motion::ArmsBehind => (0.8, 0.0),
            Motion::Kata => (0.0, 0.9),
            Motion::TurnInPlace | Motion::Idle => (0.0, 1.0),
            Motion::LieDown => (0.0, 0.8),
        }
    }
}

const CIRCLE_RADIUS: f64 = 1.1;
const WALK_LENGTH: f64 = 1.6;
const KATA_BOX: f64 = 0.5;

/// Per-take variation of a motion: the same motion by a slightly different performer.
#[derive(Clone, Debug)]
struct Style {
    amp: f64,
    tempo: f64,
    phase: f64,
    arm_hang: f64,
    elbow_rest: f64,
    sway: [f64; 4],
}

impl Style {
    fn new(rng: &mut Rng) -> Self {
        Style {
            amp: rng.range(0.85, 1.15),
            tempo: rng.range(0.9, 1.1),
            phase: rng.unit(),
            arm_hang: rng.range(6.0, 11.0),
            elbow_rest: rng.range(6.0, 16.0),
            sway: [rng.unit(), rng.unit(), rng.unit(), rng.unit()],
        }
    }
}

/// A motion prepared for one take: call [`Script::pose`] for each frame time.
#[derive(Clone, Debug)]
pub struct Script {
    motion: Motion,
    duration: f64,
    style: Style,
    fidget: Fidget,
    keys: Vec<(f64, Pose)>,
}

impl Script {
    /// Prepares `motion` for a take of `duration` seconds.
    pub fn new(motion: Motion, duration: f64, rng: &mut Rng) -> Self {
        // Its own stream, so that the scripted motion (style, kata steps) is the same with or
        // without the fidgeting on top.
        let fidget = Fidget::new(&mut rng.fork("fidget"));
        let style = Style::new(rng);
        let keys = match motion {
            Motion::Kata => kata_keys(duration, &style, rng),
            Motion::LieDown => lie_down_keys(duration, &style),
            _ => Vec::new(),
        };
        Script {
            motion,
            duration,
            style,
            fidget,
            keys,
        }
    }

    /// The pose at `t` seconds.
    pub fn pose(&self, t: f64) -> Pose {
        let mut p = self.scripted(t);
        self.fidget.apply(&mut p, t);
        p
    }

    /// The scripted pose at `t` seconds, before the fidgeting.
    fn scripted(&self, t: f64) -> Pose {
        let st = &self.style;
        match self.motion {
            Motion::Idle => idle(t, st),
            Motion::WalkBackForth => back_and_forth(t, st, 0.9, 0.9, 1.0, false),
            Motion::ArmsBehind => back_and_forth(t, st, 0.55, 0.7, 0.7, true),
            Motion::WalkCircle => circle(t, st, 0.9, 0.9, 1.0),
            Motion::BonOdori => {
                let mut p = circle(t, st, 0.3, 0.45, 0.55);
                dance_arms(&mut p, t * st.tempo);
                p
            }
            Motion::TurnInPlace => {
                let rate = (1.25 * 360.0 / self.duration.max(1e-3)).clamp(40.0, 150.0);
                let mut p = standing(st);
                gait(&mut p, st, 1.0 * st.tempo * t + st.phase, 0.3);
                p.v[idx::HEADING] = rate * t;
                p
            }
            Motion::Kata | Motion::LieDown => {
                let mut p = keyed(&self.keys, t);
                breathe(&mut p, t, st);
                p
            }
        }
    }
}

/// One smooth wandering signal: three sines of incommensurate, per-take frequencies (slow,
/// middle, quick: 0.11–0.19, 0.29–0.43 and 0.61–0.89 Hz) and random phases, so that it never
/// visibly repeats within a take yet changes within a few seconds. Its mean square is about
/// that of a unit sine (0.5), its peak at most 1.6.
#[derive(Clone, Copy, Debug)]
struct Wander {
    freq: [f64; 3],
    phase: [f64; 3],
}

impl Wander {
    const WEIGHTS: [f64; 3] = [0.6, 0.6, 0.4];
    const BANDS: [(f64, f64); 3] = [(0.11, 0.19), (0.29, 0.43), (0.61, 0.89)];

    fn new(rng: &mut Rng) -> Self {
        let mut w = Wander {
            freq: [0.0; 3],
            phase: [0.0; 3],
        };
        for (k, (lo, hi)) in Self::BANDS.into_iter().enumerate() {
            w.freq[k] = rng.range(lo, hi);
            w.phase[k] = rng.unit();
        }
        w
    }

    fn at(&self, t: f64) -> f64 {
        (0..3)
            .map(|k| Self::WEIGHTS[k] * (TAU * (self.freq[k] * t + self.phase[k])).sin())
            .sum()
    }
}

/// Per-side joint angles that fidget, and their amplitudes (degrees, as the amplitude of a
/// sine of the same mean square). Real performers never hold a joint still: wrists flex and
/// deviate, forearms turn, ankles flex and roll, hips and shoulders turn about their long
/// axes and sway out and in. Big enough that every ball joint (and wrist, ankle) turns about
/// at least two axes by a few degrees in any take of a few seconds, so that a joint fit fixes
/// its centre in every direction; small enough that each motion keeps its character. The
/// forearm turns less than the elbow bends (below), so that the elbow stays a hinge to
/// whoever looks for one; knees are pure hinges.
const FIDGET_SIDE: [(usize, f64); 9] = [
    (idx::WRIST, 7.0),
    (idx::WRIST_DEV, 5.0),
    (idx::PRONATION, 4.0),
    (idx::ANKLE, 5.0),
    (idx::ANKLE_INV, 5.5),
    (idx::HIP_ROT, 4.0),
    (idx::HIP_ABD, 2.5),
    (idx::SH_TWIST, 6.0),
    (idx::SH_ABD, 3.0),
];

/// Trunk and neck angles that fidget (on top of breathing), degrees as above.
const FIDGET_TRUNK: [(usize, f64); 5] = [
    (idx::SPINE_FLEX, 1.5),
    (idx::SPINE_BEND, 3.0),
    (idx::SPINE_TWIST, 3.0),
    (idx::NECK_FLEX, 3.0),
    (idx::NECK_TWIST, 6.0),
];

/// Hinge flexions that fidget one way only (a straight knee or elbow does not hyperextend),
/// by up to 1.6 times the amplitude (degrees): elbows and knees never hold quite still, so a
/// hinge bends even in a held pose (arms folded behind, lying, standing).
const FIDGET_HINGE: [(usize, f64); 2] = [(idx::ELBOW, 6.0), (idx::KNEE, 5.0)];

/// The small involuntary motion of a living performer, added to every motion's pose: one
/// [`Wander`] per fidgeting angle, independent per side, all scaled by how lively this
/// performer is (0.7–1.3).
#[derive(Clone, Debug)]
struct Fidget {
    lively: f64,
    side: [[Wander; FIDGET_SIDE.len()]; 2],
    hinge: [[Wander; FIDGET_HINGE.len()]; 2],
    trunk: [Wander; FIDGET_TRUNK.len()],
}

impl Fidget {
    fn new(rng: &mut Rng) -> Self {
        let lively = rng.range(0.7, 1.3);
        let mut next = || Wander::new(rng);
        let side = [
            std::array::from_fn(|_| next()),
            std::array::from_fn(|_| next()),
        ];
        let trunk = std::array::from_fn(|_| next());
        let hinge = [
            std::array::from_fn(|_| next()),
            std::array::from_fn(|_| next()),
        ];
        Fidget {
            lively,
            side,
            hinge,
            trunk,
        }
    }

    fn apply(&self, p: &mut Pose, t: f64) {
        let k = self.lively;
        for (s, waves) in self.side.iter().enumerate() {
            for ((i, amp), w) in FIDGET_SIDE.into_iter().zip(waves) {
                p.set(s, i, p.get(s, i) + k * amp * w.at(t));
            }
            for ((i, amp), w) in FIDGET_HINGE.into_iter().zip(&self.hinge[s]) {
                // The wander's peak is at most 1.6: shifted, it stays at or above zero.
                p.set(s, i, p.get(s, i) + k * amp * 0.5 * (w.at(t) + 1.6));
            }
        }
        for ((i, amp), w) in FIDGET_TRUNK.into_iter().zip(&self.trunk) {
            p.v[i] += k * amp * w.at(t);
        }
    }
}

/// Standing upright, arms hanging a little away from the thighs, elbows soft.
fn standing(st: &Style) -> Pose {
    let mut p = Pose::default();
    p.set_both(idx::SH_ABD, st.arm_hang);
    p.set_both(idx::ELBOW, st.elbow_rest);
    p.set_both(idx::SH_TWIST, 5.0);
    p.set_both(idx::KNEE, 3.0);
    p.set_both(idx::HIP_FLEX, 1.5);
    p.set_both(idx::HIP_ABD, 3.0);
    p
}

/// Small slow movements of a living performer: breathing and sway.
fn breathe(p: &mut Pose, t: f64, st: &Style) {
    let w = |f: f64, k: usize| (TAU * (f * t + st.sway[k])).sin();
    p.v[idx::SPINE_FLEX] += 1.5 * w(0.25, 0);
    p.v[idx::NECK_FLEX] += 2.0 * w(0.11, 1);
    p.v[idx::SPINE_BEND] += 1.0 * w(0.07, 2);
}

fn idle(t: f64, st: &Style) -> Pose {
    let mut p = standing(st);
    let w = |f: f64, k: usize| (TAU * (f * t + st.sway[k])).sin();
    p.v[idx::ROOT_X] = 0.012 * w(0.09, 0);
    p.v[idx::ROOT_Z] = 0.008 * w(0.13, 1);
    p.v[idx::NECK_TWIST] = 12.0 * w(0.05, 2);
    p.v[idx::HEADING] = 3.0 * w(0.03, 3);
    p.set(0, idx::ELBOW, st.elbow_rest + 4.0 * w(0.17, 3));
    p.set(1, idx::ELBOW, st.elbow_rest + 4.0 * w(0.15, 2));
    // Weight shifting from foot to foot: the pelvis tilts over one hip and the other.
    p.set(0, idx::HIP_ABD, 3.0 + 3.0 * w(0.09, 0));
    p.set(1, idx::HIP_ABD, 3.0 - 3.0 * w(0.09, 0));
    p.set_both(idx::HIP_FLEX, 1.5 + 2.0 * w(0.06, 1));
    breathe(&mut p, t, st);
    p
}

/// Legs and arm swing of a gait at cycle phase `phase` (cycles), `amp` 0 (standing) to 1.
fn gait(p: &mut Pose, st: &Style, phase: f64, amp: f64) {
    let a = amp * st.amp;
    for s in 0..2 {
        let ph = TAU * (phase + 0.5 * s as f64);
        let swing = (ph + TAU * 0.15).sin().max(0.0);
        p.set(s, idx::HIP_FLEX, 2.0 + a * (10.0 + 20.0 * ph.sin()));
        p.set(s, idx::KNEE, 4.0 + a * 55.0 * swing * swing);
        p.set(s, idx::ANKLE, a * 8.0 * (ph + 0.5).sin());
        // Arms swing against the legs: the left arm forward with the right leg.
        p.set(s, idx::SH_FLEX, a * 18.0 * (ph + TAU * 0.5).sin());
        p.set(
            s,
            idx::ELBOW,
            p.get(s, idx::ELBOW) + a * (8.0 + 8.0 * (ph + TAU * 0.5).sin()),
        );
    }
    p.v[idx::SPINE_TWIST] = a * 5.0 * (TAU * phase).sin();
}

/// Walking along the motion frame's z axis, `WALK_LENGTH` long, turning 180° at each end.
fn back_and_forth(t: f64, st: &Style, speed: f64, cadence: f64, amp: f64, behind: bool) -> Pose {
    let v = speed * st.tempo;
    let leg = WALK_LENGTH / v;
    let turn = 1.6;
    let period = 2.0 * (leg + turn);
    let k = (t / period).floor();
    let u = t - k * period;
    let base = 360.0 * k;
    let half = WALK_LENGTH / 2.0;
    let (z, heading, a) = if u < leg {
        (-half + v * u, base, amp)
    } else if u < leg + turn {
        (half, base + 180.0 * smoothstep((u - leg) / turn), 0.4)
    } else if u < 2.0 * leg + turn {
        (half - v * (u - leg - turn), base + 180.0, amp)
    } else {
        (
            -half,
            base + 180.0 + 180.0 * smoothstep((u - 2.0 * leg - turn) / turn),
            0.4,
        )
    };
    let mut p = standing(st);
    gait(&mut p, st, cadence * st.tempo * t + st.phase, a);
    p.v[idx::ROOT_Z] = z;
    p.v[idx::HEADING] = heading;
    if behind {
        arms_behind(&mut p, t, st);
    }
    breathe(&mut p, t, st);
    p
}

/// Hands clasped behind the back: upper arms back, rotated in, elbows bent.
fn arms_behind(p: &mut Pose, t: f64, st: &Style) {
    for s in 0..2 {
        p.set(
            s,
            idx::SH_FLEX,
            -28.0 + 2.0 * (TAU * (0.3 * t + st.sway[s])).sin(),
        );
        p.set(s, idx::SH_ABD, 12.0);
        p.set(s, idx::SH_HORIZ, 0.0);
        p.set(s, idx::SH_TWIST, 80.0);
        p.set(s, idx::ELBOW, 95.0);
        p.set(s, idx::WRIST, 10.0);
    }
}

/// Walking counter-clockwise (seen from above) round a circle centred on the stage.
fn circle(t: f64, st: &Style, speed: f64, cadence: f64, amp: f64) -> Pose {
    let theta = speed * st.tempo * t / CIRCLE_RADIUS;
    let mut p = standing(st);
    gait(&mut p, st, cadence * st.tempo * t + st.phase, amp);
    p.v[idx::ROOT_X] = -CIRCLE_RADIUS * theta.cos();
    p.v[idx::ROOT_Z] = CIRCLE_RADIUS * theta.sin();
    p.v[idx::HEADING] = theta.to_degrees();
    p.v[idx::ROLL] = -3.0 * speed; // lean into the turn
    breathe(&mut p, t, st);
    p
}

/// The bon-odori arm cycle of 4 s: raise above the head, bring forward, clap twice, open and
/// lower to the sides.
fn dance_arms(p: &mut Pose, t: f64) {
    let cycle = 4.0;
    let u = t.rem_euclid(cycle);
    // (time in cycle, shoulder flexion, abduction, horizontal adduction, elbow)
    let keys: [(f64, f64, f64, f64, f64); 7] = [
        (0.0, 10.0, 40.0, 0.0, 25.0),
        (1.0, 165.0, 20.0, 10.0, 20.0),
        (1.8, 80.0, 5.0, 25.0, 45.0),
        (2.3, 80.0, 5.0, 42.0, 60.0),
        (2.6, 80.0, 5.0, 20.0, 45.0),
        (2.9, 80.0, 5.0, 42.0, 60.0),
        (4.0, 10.0, 40.0, 0.0, 25.0),
    ];
    for w in keys.windows(2) {
        let (a, b) = (w[0], w[1]);
        if u >= a.0 && u <= b.0 {
            let f = smoothstep((u - a.0) / (b.0 - a.0));
            let l = |x: f64, y: f64| x + (y - x) * f;
            p.set_both(idx::SH_FLEX, l(a.1, b.1));
            p.set_both(idx::SH_ABD, l(a.2, b.2));
            p.set_both(idx::SH_HORIZ, l(a.3, b.3));
            p.set_both(idx::ELBOW, l(a.4, b.4));
            break;
        }
    }
}

/// Arm pulled back to the hip, fist up (hikite).
fn hikite(p: &mut Pose, s: usize) {
    p.set(s, idx::SH_FLEX, -35.0);
    p.set(s, idx::SH_ABD, 8.0);
    p.set(s, idx::SH_HORIZ, 0.0);
    p.set(s, idx::SH_TWIST, 0.0);
    p.set(s, idx::ELBOW, 115.0);
}

/// Arm positions of the kata's techniques.
#[derive(Clone, Copy, Debug)]
enum Tech {
    Punch,
    DownBlock,
    RisingBlock,
    OutsideBlock,
}

fn technique(p: &mut Pose, s: usize, tech: Tech) {
    let (flex, abd, horiz, twist, elbow) = match tech {
        Tech::Punch => (85.0, 0.0, 18.0, 0.0, 3.0),
        Tech::DownBlock => (35.0, 25.0, 0.0, 0.0, 5.0),
        Tech::RisingBlock => (150.0, 15.0, 20.0, 0.0, 80.0),
        Tech::OutsideBlock => (60.0, 30.0, 0.0, -40.0, 90.0),
    };
    p.set(s, idx::SH_FLEX, flex);
    p.set(s, idx::SH_ABD, abd);
    p.set(s, idx::SH_HORIZ, horiz);
    p.set(s, idx::SH_TWIST, twist);
    p.set(s, idx::ELBOW, elbow);
    hikite(p, 1 - s);
}

/// Front stance with side `f` in front.
fn front_stance(p: &mut Pose, f: usize) {
    let b = 1 - f;
    p.set(f, idx::HIP_FLEX, 35.0);
    p.set(f, idx::KNEE, 45.0);
    p.set(f, idx::ANKLE, 12.0);
    p.set(b, idx::HIP_FLEX, -22.0);
    p.set(b, idx::KNEE, 4.0);
    p.set(b, idx::ANKLE, -5.0);
    p.set_both(idx::HIP_ABD, 6.0);
}

/// Back stance with side `f` in front: weight on the bent back leg.
fn back_stance(p: &mut Pose, f: usize) {
    let b = 1 - f;
    p.set(f, idx::HIP_FLEX, 30.0);
    p.set(f, idx::KNEE, 25.0);
    p.set(b, idx::HIP_FLEX, 10.0);
    p.set(b, idx::KNEE, 55.0);
    p.set(b, idx::HIP_ABD, 15.0);
    p.set(b, idx::HIP_ROT, -30.0);
}

/// One move of the kata: turn (degrees, positive to the left), step length (m), stance and
/// technique with its side (0 left, 1 right), and how long it takes (s).
#[derive(Clone, Copy, Debug)]
struct Move {
    turn: f64,
    step: f64,
    back: bool,
    side: usize,
    tech: Tech,
    time: f64,
}

const KATA: [Move; 9] = [
    Move {
        turn: 90.0,
        step: 0.5,
        back: false,
        side: 0,
        tech: Tech::DownBlock,
        time: 1.0,
    },
    Move {
        turn: 0.0,
        step: 0.6,
        back: false,
        side: 1,
        tech: Tech::Punch,
        time: 0.7,
    },
    Move {
        turn: 180.0,
        step: 0.3,
        back: false,
        side: 1,
        tech: Tech::DownBlock,
        time: 1.1,
    },
    Move {
        turn: 0.0,
        step: 0.6,
        back: false,
        side: 0,
        tech: Tech::Punch,
        time: 0.7,
    },
    Move {
        turn: 270.0,
        step: 0.4,
        back: false,
        side: 0,
        tech: Tech::RisingBlock,
        time: 1.4,
    },
    Move {
        turn: 0.0,
        step: 0.6,
        back: false,
        side: 1,
        tech: Tech::Punch,
        time: 0.7,
    },
    Move {
        turn: -90.0,
        step: 0.4,
        back: true,
        side: 0,
        tech: Tech::OutsideBlock,
        time: 1.0,
    },
    Move {
        turn: 0.0,
        step: 0.5,
        back: true,
        side: 1,
        tech: Tech::OutsideBlock,
        time: 0.8,
    },
    Move {
        turn: -180.0,
        step: 0.3,
        back: false,
        side: 1,
        tech: Tech::Punch,
        time: 1.1,
    },
];

fn kata_keys(duration: f64, st: &Style, rng: &mut Rng) -> Vec<(f64, Pose)> {
    let mut ready = standing(st);
    ready.set_both(idx::HIP_ABD, 9.0);
    ready.set_both(idx::KNEE, 6.0);
    hikite(&mut ready, 0);
    hikite(&mut ready, 1);
    let mut keys = vec![(0.0, ready.clone()), (0.6, ready.clone())];
    let (mut t, mut heading, mut x, mut z) = (0.6, 0.0_f64, 0.0_f64, 0.0_f64);
    let mut n = 0usize;
    while t < duration + 2.0 {
        let m = KATA[n % KATA.len()];
        n += 1;
        heading += m.turn;
        let dir = (heading.to_radians().sin(), heading.to_radians().cos());
        let step = m.step * rng.range(0.9, 1.1);
        let (mut nx, mut nz) = (x + step * dir.0, z + step * dir.1);
        if nx.hypot(nz) > KATA_BOX {
            // Keep the embusen on the stage: step back instead of forward, and never beyond
            // the box.
            (nx, nz) = (x - step * dir.0, z - step * dir.1);
            let r = nx.hypot(nz);
            if r > KATA_BOX {
                (nx, nz) = (nx * KATA_BOX / r, nz * KATA_BOX / r);
            }
        }
        (x, z) = (nx, nz);
        let mut p = ready.clone();
        if m.back {
            back_stance(&mut p, m.side);
        } else {
            front_stance(&mut p, m.side);
        }
        technique(&mut p, m.side, m.tech);
        p.v[idx::SPINE_TWIST] = if m.side == 0 { -10.0 } else { 10.0 };
        p.v[idx::HEADING] = heading;
        p.v[idx::ROOT_X] = x;
        p.v[idx::ROOT_Z] = z;
        let dt = m.time / st.tempo;
        keys.push((t + 0.75 * dt, p.clone()));
        keys.push((t + dt, p.clone()));
        t += dt;
        if n % KATA.len() == 6 {
            // A front kick from the back leg: chamber, extend, retract, land.
            let k = 1 - m.side;
            let mut chamber = p.clone();
            chamber.set(k, idx::HIP_FLEX, 85.0);
            chamber.set(k, idx::KNEE, 100.0);
            chamber.set(m.side, idx::KNEE, 15.0);
            chamber.set(m.side, idx::HIP_FLEX, 5.0);
            let mut kick = chamber.clone();
            kick.set(k, idx::KNEE, 8.0);
            kick.set(k, idx::ANKLE, -30.0);
            keys.push((t + 0.3, chamber.clone()));
            keys.push((t + 0.55, kick));
            keys.push((t + 0.8, chamber));
            t += 0.8;
        }
    }
    keys
}

/// Stand, squat, sit on the floor, lie back, scaled to the take: lying from 62 % on.
fn lie_down_keys(duration: f64, st: &Style) -> Vec<(f64, Pose)> {
    let stand = standing(st);
    let mut squat = stand.clone();
    squat.set_both(idx::HIP_FLEX, 105.0);
    squat.set_both(idx::KNEE, 125.0);
    squat.set_both(idx::ANKLE, 25.0);
    squat.set_both(idx::SH_FLEX, 45.0);
    squat.v[idx::SPINE_FLEX] = 30.0;
    let mut sit = stand.clone();
    sit.set_both(idx::HIP_FLEX, 85.0);
    sit.set_both(idx::KNEE, 25.0);
    sit.set_both(idx::SH_FLEX, -40.0);
    sit.set_both(idx::ELBOW, 10.0);
    sit.v[idx::PITCH] = -15.0;
    sit.v[idx::SPINE_FLEX] = 10.0;
    let mut lie = stand.clone();
    lie.v[idx::PITCH] = -90.0;
    lie.set_both(idx::HIP_FLEX, 2.0);
    lie.set_both(idx::KNEE, 5.0);
    lie.set_both(idx::SH_ABD, 15.0);
    lie.v[idx::ROOT_Z] = -0.3;
    let d = duration;
    vec![
        (0.0, stand.clone()),
        (0.12 * d, stand),
        (0.3 * d, squat),
        (0.45 * d, sit),
        (0.62 * d, lie.clone()),
        (d, lie),
    ]
}
