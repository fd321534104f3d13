//! `kokkaku convert INPUT... --out-dir DIR`: a whole collection in one go.
//!
//! Every file is read, converted, written and dropped by one worker (rayon, `--jobs`), so
//! memory does not grow with the collection; results come back in the walk's order, so the
//! summary and the outputs are the same whatever the thread count. Inputs are opened
//! read-only; each output is written to a temporary file in its folder, flushed to disk and
//! renamed into place (the flush and rename by the committer threads, [`commit`], so that the
//! disk's latency does not hold up the next conversion), so an interrupted run leaves no half
//! file (leftover temporaries are removed by the next run); an existing output is skipped
//! unless `--force`, so a rerun converts only what is missing, and its summary keeps what the
//! earlier runs found for the outputs it skips ([`earlier`]). A file that fails is reported
//! and the rest go on.

mod commit;
mod earlier;
mod lock;
mod progress;
mod summary;
mod walk;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::input::shown;

pub(crate) use summary::{Entry, Outcome, Summary};
pub(crate) use walk::Job;

/// The file name of the summary in the output folder.
pub(crate) const SUMMARY_FILE: &str = "kokkaku-summary.yaml";

/// Below this lowest label confidence a take is flagged for review.
///
/// Calibrated on 120 generated takes the catalogue never saw (new seeds, 11/13/15 sensors):
/// every wrong label had a confidence of 0.06 or less, while half the right ones were above
/// 0.5; 0.1 flags every wrong one there.
pub(crate) const REVIEW_BELOW: f64 = 0.1;

/// How to run a bulk conversion.
pub(crate) struct BulkOptions<'a> {
    pub(crate) out_dir: &'a Path,
    /// Output ending and kind name (`bvh`, `csv`, `yaml`).
    pub(crate) ext: &'static str,
    pub(crate) jobs: Option<usize>,
    pub(crate) force: bool,
    pub(crate) glob: Option<&'a str>,
    pub(crate) quiet: bool,
    pub(crate) verbose: bool,
}

/// What converting one file gives, before it is written.
pub(crate) struct Converted {
    pub(crate) dialect: &'static str,
    pub(crate) sensors: usize,
    pub(crate) frames: usize,
    pub(crate) confidence: f64,
    pub(crate) unlabelled: usize,
    pub(crate) warnings: Vec<String>,
    pub(crate) bytes: Vec<u8>,
}

/// Why one file was not converted.
pub(crate) enum FileFailure {
    /// No reader claims it (not a motion-capture file we know).
    Unclaimed(String),
    /// Claimed, but reading, labelling or writing failed: the diagnostic's first line.
    Failed {
        dialect: Option<&'static str>,
        reason: String,
    },
}

/// Converts the bytes of one input (`origin` names it in diagnostics).
pub(crate) type ConvertFn<'a> = dyn Fn(&[u8], &str) -> Result<Converted, FileFailure> + Sync + 'a;

/// Runs the whole collection; returns the summary (also written to the output folder).
pub(crate) fn run(
    inputs: &[PathBuf],
    opts: &BulkOptions<'_>,
    convert: &ConvertFn<'_>,
) -> miette::Result<Summary> {
    std::fs::create_dir_all(opts.out_dir).map_err(|e| {
        miette::miette!(
            code = "kokkaku::convert::io",
            "{}: cannot create the output folder: {e}",
            opts.out_dir.display()
        )
    })?;
    refuse_input_folder_as_output(inputs, opts.out_dir)?;
    let _lock = lock::Lock::take(opts.out_dir)?;
    remove_stale_temporaries(opts.out_dir);
    let mut jobs = walk::jobs(inputs, opts.glob, Some(opts.out_dir))?;
    let outputs = output_paths(opts.out_dir, &jobs, opts.ext);
    keep_inputs_unwritten(&mut jobs, &outputs);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.unwrap_or(0))
        .build()
        .map_err(|e| miette::miette!("cannot start worker threads: {e}"))?;
    keep_freed_memory();
    let progress = progress::Progress::new(jobs.len() as u64, opts.quiet, opts.verbose);
    let committer = commit::Committer::start()
        .map_err(|e| miette::miette!("cannot start the output thread: {e}"))?;
    let earlier = earlier::Earliers::load(opts.out_dir, SUMMARY_FILE);
    let journal = earlier::Journal::open(opts.out_dir);
    let sinks = Sinks {
        committer: &committer,
        journal: &journal,
        earlier: &earlier,
    };
    let mut entries: Vec<Entry> = pool.install(|| {
        jobs.par_iter()
            .zip(outputs.par_iter())
            .enumerate()
            .map(|(index, (job, out))| {
                progress.start(&job.input);
                let entry = match &job.note {
                    Some(note) => noted_entry(job, note, &jobs, &outputs),
                    None => convert_job(job, out, opts, convert, &sinks, index),
                };
                let entry = match entry.outcome {
                    Outcome::Skipped if job.note.is_none() => {
                        let mut entry = entry;
                        earlier.fill(&mut entry);
                        entry
                    }
                    _ => entry,
                };
                progress.finish(&entry);
                entry
            })
            .collect()
    });
    // Outputs whose flush or rename failed after their worker moved on.
    for (index, reason) in committer.finish() {
        if let Some(e) = entries.get_mut(index) {
            e.outcome = Outcome::Failed;
            e.output = None;
            // Named by the input, as every other failure is: the log's and stderr's line.
            e.reason = Some(format!("{}: {reason}", e.input));
        }
    }
    progress.done();
    let summary = Summary::new(opts.ext, entries);
    let yaml = crate::report::to_yaml(&summary)?;
    crate::input::write_atomically(&opts.out_dir.join(SUMMARY_FILE), yaml.as_bytes()).map_err(
        |e| {
            miette::miette!(
                code = "kokkaku::convert::io",
                "cannot write the summary: {e}"
            )
        },
    )?;
    journal.remove();
    Ok(summary)
}

/// An output folder that is an input folder would be left out of its own walk (it is the
/// output folder), so nothing would be converted, and outputs would mix with the takes
/// (a CSV output is a table input to the next run): a command-line error.
fn refuse_input_folder_as_output(inputs: &[PathBuf], out_dir: &Path) -> miette::Result<()> {
    let Ok(out) = out_dir.canonicalize() else {
        return Ok(());
    };
    for input in inputs.iter().filter(|i| i.is_dir()) {
        if input.canonicalize().is_ok_and(|i| i == out) {
            return Err(miette::miette!(
                code = "kokkaku::usage",
                help = "give an output folder outside the input folder, or a new folder inside it",
                "--out-dir {} is the input folder {}",
                out_dir.display(),
                input.display()
            ));
        }
    }
    Ok(())
}

/// Fails every job whose output would be one of the run's inputs (a file given directly with
/// the output folder its own folder, `a.csv` to `--to csv`): with `--force` it would be
/// overwritten, without it skipped as if converted. Inputs are never modified.
fn keep_inputs_unwritten(jobs: &mut [Job], outputs: &[PathBuf]) {
    let inputs: BTreeMap<PathBuf, usize> = jobs
        .iter()
        .enumerate()
        .filter(|(_, j)| j.note.is_none())
        .filter_map(|(i, j)| j.input.canonicalize().ok().map(|c| (c, i)))
        .collect();
    for (i, out) in outputs.iter().enumerate() {
        // The output itself may not exist yet: its folder's canonical path and its name.
        let Some(canonical) = out
            .parent()
            .and_then(|d| d.canonicalize().ok())
            .zip(out.file_name())
            .map(|(d, n)| d.join(n))
        else {
            continue;
        };
        if let Some(&k) = inputs.get(&canonical)
            && jobs[i].note.is_none()
        {
            let why = format!(
                "its output `{}` would replace the input `{}`: not converted",
                shown(out),
                shown(&jobs[k].input)
            );
            jobs[i].note = Some(walk::Note::Failed(why));
        }
    }
}

/// Lets the allocator keep the memory one take freed for the next.
///
/// Every take allocates and frees tens of megabytes (the file, the recording, the cleaned
/// copy, the output). glibc's malloc hands blocks above its mmap threshold (128 KiB at
/// first) to the kernel and trims the heap's free top above twice that, so each take
/// faulted its memory in afresh: about 2,500 page faults a take, a sixth of its CPU time in
/// the kernel. Freeing a block mapped above the threshold raises the threshold to the
/// block's size, up to 32 MiB, and the trim threshold to twice that (mallopt(3), "dynamic
/// mmap threshold"); one untouched 31 MiB block allocated and freed here does that once,
/// costing no page. Peak memory is what it was (the largest take's working set); other
/// allocators simply allocate and free one block.
fn keep_freed_memory() {
    let block: Vec<u8> = Vec::with_capacity(31 << 20);
    drop(std::hint::black_box(block));
}

/// Where a converted take goes: the committers (its output), the journal (its entry), and
/// what earlier runs recorded (whose output an existing file is).
#[derive(Clone, Copy)]
struct Sinks<'a> {
    committer: &'a commit::Committer,
    journal: &'a earlier::Journal,
    earlier: &'a earlier::Earliers,
}

fn convert_job(
    job: &Job,
    out: &Path,
    opts: &BulkOptions<'_>,
    convert: &ConvertFn<'_>,
    sinks: &Sinks<'_>,
    index: usize,
) -> Entry {
    let Sinks {
        committer,
        journal,
        earlier,
    } = *sinks;
    let origin = shown(&job.input);
    let output = Some(shown(out));
    // An output an earlier run wrote for another input (the numbers of shared names moved
    // when an input was added before it) is not this input's: replaced, not skipped.
    let someone_elses = output
        .as_deref()
        .and_then(|o| earlier.owner(o))
        .is_some_and(|owner| owner != origin);
    if out.exists() && !opts.force && !someone_elses {
        let mut e = Entry::new(origin, Outcome::Skipped);
        e.output = output;
        e.reason = Some("the output exists (use --force to convert again)".into());
        return e;
    }
    let bytes = match crate::input::read_bytes(&job.input) {
        Ok(b) => b,
        Err(err) => {
            let mut e = Entry::new(origin, Outcome::Failed);
            e.reason = Some(first_line(&err.to_string()));
            return e;
        }
    };
    match convert_caught(convert, &bytes, &origin) {
        Ok(c) => {
            let mut e = Entry::new(origin, Outcome::Converted);
            e.dialect = Some(c.dialect);
            e.sensors = Some(c.sensors);
            e.frames = Some(c.frames);
            e.confidence = Some(crate::report::round(c.confidence, 3));
            e.review = c.confidence < REVIEW_BELOW || c.unlabelled > 0;
            e.warnings = c.warnings;
            drop(bytes);
            // Journalled before the output is queued: a committer may rename it at once, and
            // a kill between the rename and a later record would leave an output that a
            // rerun skips without its details. A record whose output never lands is unused
            // (a rerun converts that input again).
            e.output = output;
            journal.record(&e);
            if let Err(err) = committer.write(index, out, &c.bytes) {
                e.outcome = Outcome::Failed;
                e.output = None;
                e.reason = Some(format!("{}: cannot write {}: {err}", e.input, shown(out)));
            }
            e
        }
        Err(FileFailure::Unclaimed(reason)) => {
            let mut e = Entry::new(origin, Outcome::Unclaimed);
            e.reason = Some(first_line(&reason));
            e
        }
        Err(FileFailure::Failed { dialect, reason }) => {
            let mut e = Entry::new(origin, Outcome::Failed);
            e.dialect = dialect;
            e.reason = Some(first_line(&reason));
            e
        }
    }
}

/// Converts one input with a panic caught and turned into that input's failure: no input
/// should panic a reader or the engine, but if one does (a bug), the rest of the batch goes
/// on and the summary is still written, naming the file.
fn convert_caught(
    convert: &ConvertFn<'_>,
    bytes: &[u8],
    origin: &str,
) -> Result<Converted, FileFailure> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| convert(bytes, origin)))
        .unwrap_or_else(|payload| {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Err(FileFailure::Failed {
                dialect: None,
                reason: format!(
                    "{origin}: internal error while converting (a bug in kokkaku; please report it with this file): {what}"
                ),
            })
        })
}

/// The entry of something the walk listed without a file to convert.
fn noted_entry(job: &Job, note: &walk::Note, jobs: &[Job], outputs: &[PathBuf]) -> Entry {
    let origin = shown(&job.input);
    let (outcome, reason, output) = match note {
        walk::Note::Failed(why) => (Outcome::Failed, format!("{origin}: {why}"), None),
        walk::Note::NotAFile(why) => (Outcome::Unclaimed, format!("{origin}: {why}"), None),
        walk::Note::NotWalked(why) => (Outcome::Skipped, why.clone(), None),
        walk::Note::SameAs(first) => {
            let output = outputs.get(*first).map(|o| shown(o));
            let first = jobs
                .get(*first)
                .map(|j| shown(&j.input))
                .unwrap_or_default();
            (
                Outcome::Skipped,
                format!("the same file as `{first}`, converted once"),
                output,
            )
        }
    };
    let mut e = Entry::new(origin, outcome);
    e.reason = Some(reason);
    e.output = output;
    e
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").trim().to_owned()
}

/// Output paths, one per job and never two alike (two workers writing one path would leave
/// either take under it, and the summary naming both). Where two inputs would share one
/// (`a.bva` and `a.trc`), both keep their ending in the name (`a.bva.bvh`, `a.trc.bvh`);
/// where that is not enough (the same relative path below two folders given, two files of
/// one name given directly) or the name is the summary's, the first in walk order keeps it
/// and each later one gets `-2`, `-3`, … before its ending, a name no other output wants.
fn output_paths(out_dir: &Path, jobs: &[Job], ext: &str) -> Vec<PathBuf> {
    let kept = outputs_keeping_endings(out_dir, jobs, ext);
    let wanted: BTreeSet<&Path> = jobs
        .iter()
        .zip(&kept)
        .filter(|(j, _)| j.note.is_none())
        .map(|(_, p)| p.as_path())
        .collect();
    let mut taken: BTreeSet<PathBuf> = BTreeSet::from([out_dir.join(SUMMARY_FILE)]);
    let mut out = Vec::with_capacity(jobs.len());
    for (j, p) in jobs.iter().zip(&kept) {
        if j.note.is_some() || taken.insert(p.clone()) {
            out.push(p.clone());
            continue;
        }
        let stem = p
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        // Among jobs + 2 numbers one is free: every other output and the summary take one.
        let unique = (2..jobs.len() + 3)
            .map(|n| p.with_file_name(format!("{stem}-{n}.{ext}")))
            .find(|c| !wanted.contains(c.as_path()) && !taken.contains(c))
            .unwrap_or_else(|| p.clone());
        taken.insert(unique.clone());
        out.push(unique);
    }
    out
}

/// The outputs' names from the inputs', an input's ending kept where two would share one.
fn outputs_keeping_endings(out_dir: &Path, jobs: &[Job], ext: &str) -> Vec<PathBuf> {
    let plain: Vec<PathBuf> = jobs
        .iter()
        .map(|j| walk::output_path(out_dir, j, ext))
        .collect();
    let mut count: BTreeMap<&Path, usize> = BTreeMap::new();
    // Only files to convert claim an output name: a listed loop or duplicate writes nothing.
    for (j, p) in jobs.iter().zip(&plain) {
        if j.note.is_none() {
            *count.entry(p.as_path()).or_default() += 1;
        }
    }
    jobs.iter()
        .zip(&plain)
        .map(|(j, p)| {
            if count.get(p.as_path()).is_some_and(|&n| n > 1) {
                let mut name = j.relative.clone().into_os_string();
                name.push(format!(".{ext}"));
                out_dir.join(name)
            } else {
                p.clone()
            }
        })
        .collect()
}

/// Removes temporaries an interrupted run left behind (`.name.kokkaku-tmp-PID`), but not
/// those of a run still going into the same folder (its process alive, where the system says:
/// `/proc` on Linux), whose outputs would otherwise fail to land ("cannot write").
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.filter_map(Result::ok) {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            remove_stale_temporaries(&p);
        } else if name.starts_with('.')
            && let Some((_, pid)) = name.rsplit_once(".kokkaku-tmp-")
            && !another_process_alive(pid)
        {
            let _ = std::fs::remove_file(&p);
        }
    }
}

/// Whether `pid` names a running process other than this one; false where that cannot be
/// told (the temporary is then taken to be stale, as it almost always is).
fn another_process_alive(pid: &str) -> bool {
    let Ok(pid) = pid.parse::<u32>() else {
        return false;
    };
    let proc = Path::new("/proc");
    pid != std::process::id() && proc.join("self").exists() && proc.join(pid.to_string()).exists()
}

/// Prints the end-of-run summary line and, with `--review`, the takes to check.
pub(crate) fn report(summary: &Summary, out_dir: &Path, review: bool) {
    let t = &summary.totals;
    eprintln!(
        "{} inputs: {} converted, {} skipped, {} failed, {} unclaimed; {} to review; summary in {}",
        t.inputs,
        t.converted,
        t.skipped,
        t.failed,
        t.unclaimed,
        t.to_review,
        out_dir.join(SUMMARY_FILE).display()
    );
    for e in summary
        .inputs
        .iter()
        .filter(|e| matches!(e.outcome, Outcome::Failed))
    {
        eprintln!("failed: {}", e.reason.as_deref().unwrap_or(&e.input));
    }
    if review {
        for e in summary.inputs.iter().filter(|e| e.review) {
            eprintln!(
                "review: {} (lowest confidence {:.2}; check with `kokkaku render`)",
                e.input,
                e.confidence.unwrap_or(0.0)
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colliding_outputs_keep_their_endings() {
        let jobs = vec![
            Job {
                input: "d/a.bva".into(),
                relative: "a.bva".into(),
                note: None,
            },
            Job {
                input: "d/a.trc".into(),
                relative: "a.trc".into(),
                note: None,
            },
            Job {
                input: "d/b.trc".into(),
                relative: "b.trc".into(),
                note: None,
            },
        ];
        let out = output_paths(Path::new("o"), &jobs, "bvh");
        assert_eq!(
            out,
            [
                PathBuf::from("o/a.bva.bvh"),
                PathBuf::from("o/a.trc.bvh"),
                PathBuf::from("o/b.bvh")
            ]
        );
    }

    #[test]
    fn a_panic_while_converting_one_file_fails_that_file_only() {
        let dir = std::env::temp_dir().join(format!("kokkaku-panic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("in")).unwrap();
        for name in ["a.x", "b.x", "c.x"] {
            std::fs::write(dir.join("in").join(name), name).unwrap();
        }
        let out = dir.join("out");
        let opts = BulkOptions {
            out_dir: &out,
            ext: "yaml",
            jobs: Some(2),
            force: false,
            glob: None,
            quiet: true,
            verbose: false,
        };
        let convert = |bytes: &[u8], _origin: &str| {
            assert_ne!(bytes, b"b.x", "a bug met on one input");
            Ok(Converted {
                dialect: "bva",
                sensors: 1,
                frames: 1,
                confidence: 1.0,
                unlabelled: 0,
                warnings: Vec::new(),
                bytes: bytes.to_vec(),
            })
        };
        let summary = run(&[dir.join("in")], &opts, &convert).unwrap();
        let outcomes: Vec<Outcome> = summary.inputs.iter().map(|e| e.outcome).collect();
        assert_eq!(
            outcomes,
            [Outcome::Converted, Outcome::Failed, Outcome::Converted]
        );
        let reason = summary.inputs[1].reason.as_deref().unwrap_or("");
        assert!(
            reason.contains("b.x") && reason.contains("a bug met"),
            "{reason}"
        );
        assert!(out.join(SUMMARY_FILE).is_file());
        assert_eq!(std::fs::read(out.join("c.yaml")).unwrap(), b"c.x");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn outputs_still_shared_get_numbered_names_no_other_output_wants() {
        let job = |input: &str, relative: &str| Job {
            input: input.into(),
            relative: relative.into(),
            note: None,
        };
        let jobs = vec![
            job("d1/x.bva", "x.bva"),
            job("d2/x.bva", "x.bva"),
            job("d3/x.bva", "x.bva"),
            job("d4/x.bva-2.bva", "x.bva-2.bva"), // wants `x.bva-2.yaml` itself
            job("kokkaku-summary.bva", "kokkaku-summary.bva"),
        ];
        let out = output_paths(Path::new("o"), &jobs, "yaml");
        assert_eq!(
            out,
            [
                PathBuf::from("o/x.bva.yaml"),
                PathBuf::from("o/x.bva-3.yaml"),
                PathBuf::from("o/x.bva-4.yaml"),
                PathBuf::from("o/x.bva-2.yaml"),
                PathBuf::from("o/kokkaku-summary-2.yaml"),
            ]
        );
    }
}
