//! End-to-end tests of the `kokkaku` binary: one integration test binary, one module per
//! command, plus the truth test over every committed scene.

mod cli;
mod convert;
mod export;
mod scenes;
mod support;
