//! The synthetic performer: a kinematic body doing scripted motions with sensors strapped to
//! its segments, so tests have takes whose right labelling and joint centres are known.
//!
//! - [`TakeSpec`] says what to generate (motion, height, rate, frames, seed, missing parts,
//!   shuffling, names, artefacts); [`generate`] turns it into a [`Take`]: a
//!   [`Recording`](kokkaku_model::Recording) in the canonical frame (right-handed, y up,
//!   metres, origin at the transmitter, orientations present) and its [`Truth`].
//! - [`catalogue`] is the committed fixture set that `cargo xtask fixtures` writes through every
//!   dialect writer; [`full_catalogue`] the long takes of `--full`.
//! - [`cmu`] straps virtual sensors to the bones of real motion (CMU BVH clips).
//!
//! Everything is a pure function of the seed: a small `SplitMix64` generator ([`Rng`]) and
//! IEEE f64 arithmetic, with no hash-ordered iteration, so that files are byte-identical from
//! run to run. (Trigonometry comes from the platform's libm; a last-ulp difference could in
//! principle change a printed digit on another platform, which the regeneration test would
//! catch.)

mod artefacts;
mod body;
mod catalogue;
pub mod cmu;
mod motion;
mod pose;
mod rng;
mod take;
mod truth;

pub use artefacts::{ArtefactEvent, ArtefactKind, Artefacts};
pub use body::{Body, Segment, SegmentFrame, joint_name};
pub use catalogue::{
    FixtureKind, FixtureSpec, PRIMARY_DIALECT, axes_token, catalogue, full_catalogue,
    generate_fixture,
};
pub use motion::{Motion, Script};
pub use pose::{Pose, idx};
pub use rng::Rng;
pub use take::{Mounting, Take, TakeSpec, generate};
pub use truth::{SensorTruth, TRUTH_FRAMES, Truth, TruthError, read_truth, truth_path};
