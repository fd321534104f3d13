//! The take of one sweep seed, shared by the `sweep` and `debug` examples.

use kokkaku_model::Part;
use kokkaku_synth::{Motion, Rng, TakeSpec};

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
