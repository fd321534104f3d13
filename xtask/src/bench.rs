//! `cargo xtask bench bulk`: the archivist's benchmark — a 600-take collection at the paper's
//! sizes (11–15 sensors, about 3,000–4,600 frames each, several dialects, nested folders)
//! converted to BVH end to end by the release binary, with one and with two jobs, timing the
//! wall clock and reading the peak resident memory from `/proc` (`VmHWM`, sampled).
//!
//! The collection is generated once into `scratch/bulk-600/` by the synthetic performer and
//! reused; outputs go to `scratch/bulk-out-*` and are removed before each run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use kokkaku_model::{Part, WriteOptions};
use kokkaku_synth::{Motion, TakeSpec, generate};

/// Writes the collection unless it is there already; returns its folder and total bytes.
fn collection(root: &Path, takes: usize) -> anyhow::Result<(PathBuf, u64)> {
    let dir = root.join(format!("scratch/bulk-{takes}"));
    // Beside the collection, not in it: the converter would list it as unclaimed.
    let done = root.join(format!("scratch/bulk-{takes}.complete"));
    if !done.exists() {
        let _ = std::fs::remove_dir_all(&dir);
        let writers: Vec<_> = kokkaku_formats::registry()
            .iter()
            .filter(|r| r.has_writer() && r.info().orientations)
            .collect();
        if writers.is_empty() {
            bail!("no 6-DOF dialect has a writer");
        }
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
        for i in 0..takes {
            let motion = Motion::ALL[i % Motion::ALL.len()];
            let mut spec = TakeSpec::new(motion, 10_000 + i as u64);
            spec.frames = 3000 + (i * 797) % 1601;
            spec.rate_hz = [60.0, 100.0, 120.0][i % 3];
            spec.height_m = 1.45 + 0.45 * ((i * 37) % 100) as f64 / 100.0;
            spec.missing = missing_sets[i % 3].to_vec();
            spec.shuffle = true;
            let take = generate(&spec);
            let writer = writers[i % writers.len()];
            let bytes = writer
                .write(&take.recording, &WriteOptions::default())
                .with_context(|| format!("writing take {i} as {}", writer.info().id))?;
            let ext = writer.info().extensions.first().copied().unwrap_or("dat");
            let path = dir
                .join(format!("day{:02}", i % 12))
                .join(writer.info().id)
                .join(format!("take{i:03}.{ext}"));
            std::fs::create_dir_all(path.parent().unwrap_or(&dir))?;
            std::fs::write(&path, bytes)?;
        }
        std::fs::write(&done, b"")?;
    }
    let mut bytes = 0;
    let mut stack = vec![dir.clone()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d)?.filter_map(Result::ok) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                bytes += e.metadata()?.len();
            }
        }
    }
    Ok((dir, bytes))
}

/// Runs the binary, sampling its peak resident memory; returns (wall time, peak KiB).
fn timed(binary: &Path, args: &[&str]) -> anyhow::Result<(Duration, u64)> {
    let start = Instant::now();
    let mut child = Command::new(binary).args(args).spawn()?;
    let status_file = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status_file)
            && let Some(kb) = text
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        {
            peak = peak.max(kb);
        }
        if let Some(status) = child.try_wait()? {
            let elapsed = start.elapsed();
            if status.code() == Some(2) {
                bail!("the conversion failed to start");
            }
            return Ok((elapsed, peak));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

pub(crate) fn run(root: &Path, takes: usize) -> anyhow::Result<()> {
    crate::ci::run_in(
        root,
        "cargo",
        &["build", "--release", "-p", "kokkaku-cli"],
        &[],
    )?;
    let binary = root.join("target/release/kokkaku");
    let (dir, bytes) = collection(root, takes)?;
    eprintln!(
        "bench: {takes} takes, {:.1} MB in {}",
        bytes as f64 / 1e6,
        dir.display()
    );
    let mut times = Vec::new();
    for jobs in [1, 2] {
        let out = root.join(format!("scratch/bulk-out-{jobs}"));
        let _ = std::fs::remove_dir_all(&out);
        let (elapsed, peak_kib) = timed(
            &binary,
            &[
                "convert",
                &dir.display().to_string(),
                "--out-dir",
                &out.display().to_string(),
                "--to",
                "bvh",
                "--jobs",
                &jobs.to_string(),
                "--quiet",
            ],
        )?;
        let summary = std::fs::read_to_string(out.join("kokkaku-summary.yaml")).unwrap_or_default();
        let converted = summary
            .lines()
            .find_map(|l| l.trim().strip_prefix("converted: "))
            .unwrap_or("?")
            .to_owned();
        println!(
            "jobs {jobs}: {:.2} s wall, peak RSS {:.1} MiB, {converted} of {takes} converted, {:.0} MB/s of input",
            elapsed.as_secs_f64(),
            peak_kib as f64 / 1024.0,
            bytes as f64 / 1e6 / elapsed.as_secs_f64()
        );
        times.push(elapsed.as_secs_f64());
    }
    println!("speed-up from 1 to 2 jobs: {:.2}×", times[0] / times[1]);
    Ok(())
}
