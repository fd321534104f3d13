//! Take `i` of the bulk collection, as `xtask/src/bench.rs` specifies it (before a dialect
//! writes it), shared by the label bench and the `fingerprint` example: every third take has
//! 15, 13 and 11 sensors, 3,000–4,600 frames at 60, 100 or 120 Hz.

use kokkaku_model::{Part, Recording};
use kokkaku_synth::{Motion, TakeSpec, generate};

/// Take `i` of the bulk collection.
pub(crate) fn bulk_take(i: usize) -> Recording {
    let missing_sets: [&[Part]; 3] = [
        &[],
        &[Part::LeftForearm, Part::RightShin],
        &[
            Part::LeftUpperArm,
            Part::RightForearm,
            Part::LeftThigh,
            Part::RightShin,
        ],
    ];
    let mut spec = TakeSpec::new(Motion::ALL[i % Motion::ALL.len()], 10_000 + i as u64);
    spec.frames = 3000 + (i * 797) % 1601;
    spec.rate_hz = [60.0, 100.0, 120.0][i % 3];
    spec.height_m = 1.45 + 0.45 * ((i * 37) % 100) as f64 / 100.0;
    spec.missing = missing_sets[i % 3].to_vec();
    spec.shuffle = true;
    generate(&spec).recording
}
