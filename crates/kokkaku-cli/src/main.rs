//! The `kokkaku` binary.
fn main() {}
