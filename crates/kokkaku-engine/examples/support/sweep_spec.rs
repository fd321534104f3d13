//! The take of one sweep seed, shared by the `sweep` and `debug` examples.

use kokkaku_model::Part;
use kokkaku_synth::{Artefacts, Motion, Rng, TakeSpec};

/// The take of one seed: every choice drawn from the seed alone, so a seed names a take.
pub(crate) fn spec(seed: u64, frames: usize) -> TakeSpec {
    let mut rng = Rng::new(seed).fork("sweep");
    let motion = Motion::ALL[(seed % Motion::ALL.len() as u64) as usize];
    let sensors = [15, 13, 11][((seed / Motion::ALL.len() as u64) % 3) as usize];
    let mut s = TakeSpec::new(motion, seed);
    s.frames = frames;
    s.shuffle = true;
    s.height_m = rng.range(1.45, 1.90);
    s.rate_hz = [30.0, 40.0, 60.0, 100.0][rng.below(4)];
    s.heading_deg = rng.range(0.0, 360.0);
    // 13 sensors: one arm and one leg lose a segment; 11: every limb does.
    let limbs: &[[Part; 2]] = &[
        [Part::LeftUpperArm, Part::LeftForearm],
        [Part::RightUpperArm, Part::RightForearm],
        [Part::LeftThigh, Part::LeftShin],
        [Part::RightThigh, Part::RightShin],
    ];
    let chosen: Vec<usize> = match sensors {
        15 => vec![],
        13 => vec![rng.below(2), 2 + rng.below(2)],
        _ => vec![0, 1, 2, 3],
    };
    for l in chosen {
        s.missing.push(limbs[l][rng.below(2)]);
    }
    s
}

/// The tracker artefacts of one seed at realistic levels, drawn from the seed's own fork so
/// that the take's other choices (and so every clean take) stay as they are: position noise
/// 0–3 mm, angle noise 0–1°, 0–8 zero-record bursts, 0–6 frozen bursts, 0–4 hemisphere
/// flips, drift 0–2 cm at 1 m.
#[allow(
    dead_code,
    reason = "not every example that includes this file uses it"
)]
pub(crate) fn artefacts(seed: u64) -> Artefacts {
    let mut rng = Rng::new(seed).fork("artefacts");
    Artefacts {
        noise_mm: rng.range(0.0, 3.0),
        angle_noise_deg: rng.range(0.0, 1.0),
        dropouts: rng.below(9),
        frozen: rng.below(7),
        flips: rng.below(5),
        drift: rng.range(0.0, 0.02),
    }
}

/// The take of one seed, with the seed's artefacts when `with_artefacts`.
#[allow(
    dead_code,
    reason = "not every example that includes this file uses it"
)]
pub(crate) fn spec_with(seed: u64, frames: usize, with_artefacts: bool) -> TakeSpec {
    let mut s = spec(seed, frames);
    if with_artefacts {
        s.artefacts = artefacts(seed);
    }
    s
}

/// One line naming the artefacts of a take (empty for a clean take).
#[allow(
    dead_code,
    reason = "not every example that includes this file uses it"
)]
pub(crate) fn describe(a: &Artefacts) -> String {
    if a.is_none() {
        return String::new();
    }
    format!(
        " artefacts noise {:.1}mm angle {:.2}° zero {} frozen {} flips {} drift {:.1}cm",
        a.noise_mm,
        a.angle_noise_deg,
        a.dropouts,
        a.frozen,
        a.flips,
        a.drift * 100.0
    )
}
