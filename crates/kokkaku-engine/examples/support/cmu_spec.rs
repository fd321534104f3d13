//! The CMU take of one `cmu_sweep` seed, shared by the example and the engine's tests: the
//! clip, frame step, length, start, missing segments and artefacts drawn from the seed alone.

use kokkaku_model::Part;
use kokkaku_synth::Artefacts;
use kokkaku_synth::cmu::CmuSpec;

/// The clips of `fixtures/sources/cmu/`, in the order a seed picks from.
pub(crate) const CLIPS: [&str; 3] = ["131_01", "131_02", "131_03"];

/// A small deterministic generator (SplitMix64): the sweep must give the same takes on
/// every machine.
struct Mix(u64);

impl Mix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// Limb segments a take may lack (the paper's preconditions, `labelling.md`): per arm the
/// upper arm or the forearm, per leg the thigh or the shin, never both; hands, feet, hips,
/// chest and head always present.
fn missing(r: &mut Mix) -> Vec<Part> {
    use Part::{
        LeftForearm, LeftShin, LeftThigh, LeftUpperArm, RightForearm, RightShin, RightThigh,
        RightUpperArm,
    };
    let limbs = [
        [LeftUpperArm, LeftForearm],
        [RightUpperArm, RightForearm],
        [LeftThigh, LeftShin],
        [RightThigh, RightShin],
    ];
    let count = [0, 0, 2, 4][r.below(4) as usize];
    let mut order: Vec<usize> = (0..4).collect();
    for i in (1..4).rev() {
        order.swap(i, r.below(i as u64 + 1) as usize);
    }
    order[..count]
        .iter()
        .map(|&l| limbs[l][r.below(2) as usize])
        .collect()
}

/// The take of one seed: the index of its clip in [`CLIPS`] and its spec.
pub(crate) fn spec(seed: u64) -> (usize, CmuSpec) {
    let mut r = Mix(seed ^ 0xC0FF_EE00);
    let clip = r.below(CLIPS.len() as u64) as usize;
    let mut spec = CmuSpec::new(CLIPS[clip], 20_000 + seed);
    spec.step = [1, 2, 4][r.below(3) as usize];
    spec.frames = 120 + r.below(600) as usize;
    spec.start = r.below(300) as usize;
    spec.missing = missing(&mut r);
    spec.shuffle = true;
    if r.below(3) == 0 {
        spec.artefacts = Artefacts {
            dropouts: 2,
            frozen: 2,
            ..Artefacts::none()
        };
    }
    (clip, spec)
}
