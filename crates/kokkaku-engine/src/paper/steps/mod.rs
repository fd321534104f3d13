//! The paper's steps, one module each; each module's `//!` states its input assumptions and
//! output guarantees.

pub(super) mod s1_prune;
pub(super) mod s2_head;
pub(super) mod s3_chest;
pub(super) mod s4_hips;
pub(super) mod s5_body_plan;
pub(super) mod s6_extremities;
pub(super) mod s7_sides;
pub(super) mod s8_arms;
pub(super) mod s9_legs;

#[cfg(test)]
pub(super) mod fixture;
