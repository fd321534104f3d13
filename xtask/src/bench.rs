//! `cargo xtask bench bulk`: the archivist's benchmark — a 600-take collection at the paper's
//! sizes (11–15 sensors, about 3,000–4,600 frames each, several dialects, nested folders)
//! converted to BVH end to end by the release binary, with one and with two jobs, timing the
//! wall clock and reading the peak resident memory (`VmHWM`) and the CPU time (user + system
//! over every thread) from `/proc`, sampled. The CPU time and the load average beside each
//! run say how far a wall time on a shared machine is from what an idle one would give.
//!
//! The collection is generated into `scratch/bulk-600/` by the synthetic performer and reused
//! while a fingerprint of its first takes (in `scratch/bulk-600.complete`) still matches what
//! this build writes; outputs go to `scratch/bulk-out-*` and are removed before each run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use kokkaku_model::{Part, WriteOptions};
use kokkaku_synth::{Motion, TakeSpec, generate};

/// The relative path and bytes of take `i` of the collection.
fn take_file(
    writers: &[&'static dyn kokkaku_model::FormatReader],
    i: usize,
) -> anyhow::Result<(PathBuf, Vec<u8>)> {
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
    let path = PathBuf::from(format!("day{:02}", i % 12))
        .join(writer.info().id)
        .join(format!("take{i:03}.{ext}"));
    Ok((path, bytes))
}

/// FNV-1a over the first two takes' bytes: changes when the synthetic performer or a writer
/// does, so a collection written by an older build is written again rather than measured.
fn fingerprint(writers: &[&'static dyn kokkaku_model::FormatReader]) -> anyhow::Result<String> {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for i in 0..2 {
        for b in take_file(writers, i)?.1 {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    Ok(format!("{h:016x}\n"))
}

/// Writes the collection unless the same build's is there already; returns its folder and
/// total bytes.
fn collection(root: &Path, takes: usize) -> anyhow::Result<(PathBuf, u64)> {
    let dir = root.join(format!("scratch/bulk-{takes}"));
    // Beside the collection, not in it: the converter would list it as unclaimed.
    let done = root.join(format!("scratch/bulk-{takes}.complete"));
    let writers: Vec<&'static dyn kokkaku_model::FormatReader> = kokkaku_formats::registry()
        .iter()
        .filter(|r| r.has_writer() && r.info().orientations)
        .collect();
    if writers.is_empty() {
        bail!("no 6-DOF dialect has a writer");
    }
    let print = fingerprint(&writers)?;
    if std::fs::read_to_string(&done).ok().as_deref() != Some(print.as_str()) {
        eprintln!("bench: writing the collection into {}", dir.display());
        let _ = std::fs::remove_file(&done);
        let _ = std::fs::remove_dir_all(&dir);
        for i in 0..takes {
            let (rel, bytes) = take_file(&writers, i)?;
            let path = dir.join(rel);
            std::fs::create_dir_all(path.parent().unwrap_or(&dir))?;
            std::fs::write(&path, bytes)?;
        }
        std::fs::write(&done, print)?;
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

/// What one timed run measured.
struct Run {
    wall: Duration,
    /// Peak resident memory, KiB.
    peak_kib: u64,
    /// User + system CPU seconds of every thread.
    cpu_s: f64,
}

/// Clock ticks per second of `/proc/PID/stat` (`USER_HZ`, 100 on every Linux we run on).
const TICKS_PER_S: f64 = 100.0;

/// User + system ticks of a process (all its threads) from `/proc/PID/stat`.
fn cpu_ticks(stat: &str) -> Option<u64> {
    // Fields after the command name (which may hold spaces) in parentheses: state is the
    // 3rd field, utime the 14th and stime the 15th.
    let rest = &stat[stat.rfind(')')? + 1..];
    let mut f = rest.split_whitespace().skip(11);
    let utime: u64 = f.next()?.parse().ok()?;
    let stime: u64 = f.next()?.parse().ok()?;
    Some(utime + stime)
}

/// The 1-minute load average.
fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".into())
}

/// Runs the binary, sampling its peak resident memory and CPU time.
fn timed(binary: &Path, args: &[&str]) -> anyhow::Result<Run> {
    let start = Instant::now();
    let mut child = Command::new(binary).args(args).spawn()?;
    let status_file = format!("/proc/{}/status", child.id());
    let stat_file = format!("/proc/{}/stat", child.id());
    let mut peak = 0;
    let mut ticks = 0;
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
        // Read before reaping: an exited child not yet waited for still shows its totals.
        if let Some(t) = std::fs::read_to_string(&stat_file)
            .ok()
            .as_deref()
            .and_then(cpu_ticks)
        {
            ticks = ticks.max(t);
        }
        if let Some(status) = child.try_wait()? {
            let wall = start.elapsed();
            if status.code() == Some(2) {
                bail!("the conversion failed to start");
            }
            return Ok(Run {
                wall,
                peak_kib: peak,
                cpu_s: ticks as f64 / TICKS_PER_S,
            });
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
        let load_before = load();
        let run = timed(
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
        let wall = run.wall.as_secs_f64();
        println!(
            "jobs {jobs}: {wall:.2} s wall, {:.2} s CPU (user + system), peak RSS {:.1} MiB, {converted} of {takes} converted, {:.0} MB/s of input; load {load_before} before, {} after",
            run.cpu_s,
            run.peak_kib as f64 / 1024.0,
            bytes as f64 / 1e6 / wall,
            load()
        );
        times.push(wall);
    }
    println!("speed-up from 1 to 2 jobs: {:.2}×", times[0] / times[1]);
    Ok(())
}
