//! Step 9, legs.
//!
//! Input: hips and the labelled feet. Output: as step 8 between the hips and each foot:
//! thigh (nearer the hips) and shin; a single node is the thigh if nearer the hips than the
//! foot, else the shin.

use kokkaku_model::Limb;

use super::super::{PaperState, StepResult};
use super::s8_arms::chains;

pub(crate) fn run(st: &mut PaperState) -> StepResult {
    let hips = st.hips.ok_or("no hips")?;
    let feet = st.feet.clone();
    Ok(chains(st, hips, &feet, Limb::Leg))
}
