//! Which files a bulk run converts: the inputs given, folders walked recursively (sorted, so
//! the order never depends on the file system), filtered by `--glob`, each with the path its
//! output takes under the output folder (the tree below a folder input is mirrored).
//!
//! Nothing below a folder is passed over in silence, because an archivist reads the summary
//! as the list of what the archive holds: symbolic links are followed (to a file: converted
//! under the link's name; to a folder: walked, mirrored under the link's name), a link that
//! leads nowhere and a folder that cannot be listed are failed inputs with the system's
//! reason, a link back to a folder being walked (a loop) is listed and not followed, a
//! FIFO, socket or device is listed and never opened (reading a FIFO would block the run),
//! and a file reached twice (a link into the archive, an input given twice) is converted once
//! and listed the second time with the path it was converted under. A folder holding an
//! earlier run's summary is that run's output, listed and not walked.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::SUMMARY_FILE;
use crate::input::shown;

/// One file to convert, or one thing found that is listed without being converted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Job {
    /// The input as it will be named in logs and the summary.
    pub(crate) input: PathBuf,
    /// The output's path relative to the output folder, without its new ending.
    pub(crate) relative: PathBuf,
    /// Why this is listed but not converted; `None` for a file to convert.
    pub(crate) note: Option<Note>,
}

impl Job {
    fn file(input: PathBuf, relative: PathBuf) -> Self {
        Job {
            input,
            relative,
            note: None,
        }
    }
}

/// Why an entry of the walk is listed but not converted.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Note {
    /// It cannot be read or listed (a dangling link, an unreadable folder): a failed input.
    Failed(String),
    /// Not a regular file (FIFO, socket, device): unclaimed, never opened.
    NotAFile(String),
    /// A folder not walked: a link back to a folder being walked (its files are listed under
    /// the folder), or an earlier run's output folder. Skipped.
    NotWalked(String),
    /// The same file as the job with this index (by walk order): skipped, converted once.
    SameAs(usize),
}

/// Why the inputs could not be listed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub(crate) enum WalkError {
    #[error("{0}: no such file or folder")]
    #[diagnostic(code(kokkaku::convert::no_input))]
    Missing(String),
    #[error("--glob `{pattern}`: {message}")]
    #[diagnostic(code(kokkaku::usage))]
    Glob { pattern: String, message: String },
}

/// One thing found below a folder, before the glob.
struct Found {
    path: PathBuf,
    /// A folder that could not be listed: kept whatever `--glob` says, since it may hold
    /// files the pattern would take.
    unlisted: bool,
    /// Reached through a symbolic link (the link itself or a linked folder above it).
    via_link: bool,
    note: Option<Note>,
}

/// Lists the jobs for these inputs. `glob` filters files by their path relative to the folder
/// given (or by their name, for files given directly); `skip` leaves out a folder (the
/// output folder, when it lies inside an input folder).
pub(crate) fn jobs(
    inputs: &[PathBuf],
    glob: Option<&str>,
    skip: Option<&Path>,
) -> Result<Vec<Job>, WalkError> {
    let pattern = glob
        .map(|g| {
            glob::Pattern::new(g).map_err(|e| WalkError::Glob {
                pattern: g.to_owned(),
                message: e.to_string(),
            })
        })
        .transpose()?;
    let skip = skip.and_then(|s| s.canonicalize().ok());
    let mut out = Vec::new();
    let mut via_link = Vec::new();
    for input in inputs {
        if input.is_dir() {
            let mut found = Vec::new();
            let mut ancestors = Vec::new();
            walk(input, false, &mut ancestors, &mut found, skip.as_deref());
            found.sort_by(|a, b| a.path.cmp(&b.path));
            for f in found {
                let relative = f.path.strip_prefix(input).unwrap_or(&f.path).to_path_buf();
                if f.unlisted || pattern.as_ref().is_none_or(|p| p.matches_path(&relative)) {
                    via_link.push(f.via_link);
                    out.push(Job {
                        input: f.path,
                        relative,
                        note: f.note,
                    });
                }
            }
        } else if let Ok(meta) = std::fs::metadata(input) {
            let relative = PathBuf::from(input.file_name().unwrap_or_default());
            if pattern.as_ref().is_none_or(|p| p.matches_path(&relative)) {
                let mut job = Job::file(input.clone(), relative);
                if !meta.is_file() {
                    job.note = Some(Note::NotAFile(not_a_file(&meta)));
                }
                via_link.push(false);
                out.push(job);
            }
        } else {
            return Err(WalkError::Missing(shown(input)));
        }
    }
    mark_duplicates(&mut out, &via_link);
    Ok(out)
}

/// Lists `dir` into `found`. `ancestors` holds the canonical paths of the folders being
/// walked, so a link back to one of them is seen as a loop instead of being followed for ever.
fn walk(
    dir: &Path,
    via_link: bool,
    ancestors: &mut Vec<PathBuf>,
    found: &mut Vec<Found>,
    skip: Option<&Path>,
) {
    let canonical = dir.canonicalize().ok();
    if let (Some(s), Some(d)) = (skip, &canonical)
        && d == s
    {
        return;
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) => {
            found.push(unlisted(dir, via_link, &e));
            return;
        }
    };
    if let Some(d) = &canonical {
        ancestors.push(d.clone());
    }
    for e in entries {
        let e = match e {
            Ok(e) => e,
            Err(err) => {
                found.push(unlisted(dir, via_link, &err));
                break;
            }
        };
        let p = e.path();
        let Ok(kind) = e.file_type() else {
            found.push(failed(p, via_link, "cannot tell what it is"));
            continue;
        };
        let link = kind.is_symlink();
        let meta = if link {
            match std::fs::metadata(&p) {
                Ok(m) => m,
                Err(err) => {
                    let target = std::fs::read_link(&p)
                        .map(|t| shown(&t))
                        .unwrap_or_default();
                    let why =
                        format!("a symbolic link to `{target}` that cannot be followed: {err}");
                    found.push(failed(p, via_link, &why));
                    continue;
                }
            }
        } else {
            match e.metadata() {
                Ok(m) => m,
                Err(err) => {
                    found.push(failed(p, via_link, &err.to_string()));
                    continue;
                }
            }
        };
        let reached_by_link = via_link || link;
        if meta.is_dir() {
            let target = p.canonicalize().ok();
            if link && let Some(t) = target.filter(|t| ancestors.contains(t)) {
                found.push(Found {
                    unlisted: false,
                    path: p,
                    via_link: true,
                    note: Some(Note::NotWalked(format!(
                        "a symbolic link back to `{}`, a folder being walked: not followed",
                        shown(&t)
                    ))),
                });
                continue;
            }
            if is_earlier_output(&p) {
                let why = format!(
                    "an earlier run's output folder (it holds kokkaku's `{SUMMARY_FILE}`): not walked"
                );
                found.push(Found {
                    unlisted: false,
                    path: p,
                    via_link: reached_by_link,
                    note: Some(Note::NotWalked(why)),
                });
                continue;
            }
            walk(&p, reached_by_link, ancestors, found, skip);
        } else {
            let note = (!meta.is_file()).then(|| Note::NotAFile(not_a_file(&meta)));
            found.push(Found {
                unlisted: false,
                path: p,
                via_link: reached_by_link,
                note,
            });
        }
    }
    if canonical.is_some() {
        ancestors.pop();
    }
}

/// Whether a folder below an input is an earlier run's output folder: it holds a summary
/// that kokkaku wrote (its first key says so). Walking it would read the earlier outputs as
/// takes (a labelled CSV is a table to the table reader, and fails there) and list the
/// summary as unclaimed; a folder given as an input itself is walked whatever it holds.
fn is_earlier_output(dir: &Path) -> bool {
    use std::io::Read as _;
    let mut head = [0u8; 9];
    std::fs::File::open(dir.join(SUMMARY_FILE))
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| &head == b"kokkaku: ")
}

fn unlisted(dir: &Path, via_link: bool, e: &std::io::Error) -> Found {
    Found {
        unlisted: true,
        path: dir.to_path_buf(),
        via_link,
        note: Some(Note::Failed(format!("cannot list the folder: {e}"))),
    }
}

fn failed(path: PathBuf, via_link: bool, why: &str) -> Found {
    Found {
        unlisted: false,
        path,
        via_link,
        note: Some(Note::Failed(why.to_owned())),
    }
}

fn not_a_file(meta: &std::fs::Metadata) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe), not a file: not read".into();
        }
        if t.is_socket() {
            return "a socket, not a file: not read".into();
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device, not a file: not read".into();
        }
    }
    let _ = meta;
    "not a regular file: not read".into()
}

/// Marks every file reached a second time (the same file by its canonical path) as the same
/// as its first: the one reached without a symbolic link if there is one (so a link into the
/// archive does not take the file's own place), else the first in walk order.
fn mark_duplicates(jobs: &mut [Job], via_link: &[bool]) {
    let mut groups: BTreeMap<PathBuf, Vec<usize>> = BTreeMap::new();
    for (i, j) in jobs.iter().enumerate() {
        if j.note.is_none()
            && let Ok(c) = j.input.canonicalize()
        {
            groups.entry(c).or_default().push(i);
        }
    }
    for members in groups.values().filter(|m| m.len() > 1) {
        let first = members
            .iter()
            .copied()
            .find(|&i| !via_link[i])
            .unwrap_or(members[0]);
        for &i in members.iter().filter(|&&i| i != first) {
            jobs[i].note = Some(Note::SameAs(first));
        }
    }
}

/// The output path of a job: under `out_dir`, with the input's ending replaced by `ext`
/// (`take.bva` → `take.bvh`); the input's ending is kept in the name where two inputs would
/// otherwise collide is the caller's concern.
pub(crate) fn output_path(out_dir: &Path, job: &Job, ext: &str) -> PathBuf {
    out_dir.join(&job.relative).with_extension(ext)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_are_walked_sorted_and_mirrored() {
        let dir = std::env::temp_dir().join(format!("kokkaku-walk-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("b/c")).unwrap();
        std::fs::write(dir.join("b/c/z.bva"), "").unwrap();
        std::fs::write(dir.join("a.bva"), "").unwrap();
        std::fs::write(dir.join("b/y.trc"), "").unwrap();
        let jobs = jobs(std::slice::from_ref(&dir), None, None).unwrap();
        let rel: Vec<String> = jobs
            .iter()
            .map(|j| j.relative.display().to_string())
            .collect();
        assert_eq!(rel, ["a.bva", "b/c/z.bva", "b/y.trc"]);
        let only = super::jobs(std::slice::from_ref(&dir), Some("**/*.bva"), None).unwrap();
        assert_eq!(only.len(), 2);
        assert_eq!(
            output_path(Path::new("out"), &jobs[1], "bvh"),
            Path::new("out/b/c/z.bvh")
        );
        let skipped = super::jobs(std::slice::from_ref(&dir), None, Some(&dir.join("b"))).unwrap();
        assert_eq!(skipped.len(), 1);
        assert!(super::jobs(&[dir.join("nope")], None, None).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
