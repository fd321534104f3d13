//! `cargo xtask sniff FILE…`: every reader's confidence for each file.

use std::path::PathBuf;

use anyhow::Context as _;
use kokkaku_model::Registry;

pub(crate) fn run(files: &[PathBuf]) -> anyhow::Result<()> {
    for file in files {
        let bytes = std::fs::read(file).with_context(|| format!("reading {}", file.display()))?;
        println!("{}", file.display());
        for (id, confidence) in Registry::global().sniff_all(&bytes) {
            match confidence {
                Some(c) => println!("  {id:32} {}", c.0),
                None => println!("  {id:32} -"),
            }
        }
        match Registry::global().probe(&bytes, &file.display().to_string()) {
            Ok(r) => println!("  => {}", r.info().id),
            Err(e) => println!("  => {e}"),
        }
    }
    Ok(())
}
