//! End-to-end tests of the `kokkaku` binary: one integration test binary, one module per
//! command, plus the truth test over every committed scene.

#![allow(clippy::unwrap_used, reason = "test helpers fail loudly on any error")]
#![allow(
    clippy::case_sensitive_file_extension_comparisons,
    reason = "fixture names are ours and lower case"
)]
#![allow(
    clippy::too_many_lines,
    reason = "an end-to-end scenario reads best as one story"
)]

mod archive;
mod cli;
mod convert;
mod export;
mod scenes;
mod support;
