//! Which files a bulk run converts: the inputs given, folders walked recursively (sorted, so
//! the order never depends on the file system), filtered by `--glob`, each with the path its
//! output takes under the output folder (the tree below a folder input is mirrored).

use std::path::{Path, PathBuf};

/// One file to convert.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Job {
    /// The input as it will be named in logs and the summary.
    pub(crate) input: PathBuf,
    /// The output's path relative to the output folder, without its new ending.
    pub(crate) relative: PathBuf,
}

/// Why the inputs could not be listed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub(crate) enum WalkError {
    #[error("{0}: no such file or folder")]
    #[diagnostic(code(kokkaku::convert::no_input))]
    Missing(String),
    #[error("{path}: cannot list the folder: {source}")]
    #[diagnostic(code(kokkaku::convert::io))]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("--glob `{pattern}`: {message}")]
    #[diagnostic(code(kokkaku::usage))]
    Glob { pattern: String, message: String },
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
    for input in inputs {
        if input.is_dir() {
            let mut files = Vec::new();
            walk(input, &mut files, skip.as_deref())?;
            files.sort();
            for f in files {
                let relative = f.strip_prefix(input).unwrap_or(&f).to_path_buf();
                if pattern.as_ref().is_none_or(|p| p.matches_path(&relative)) {
                    out.push(Job { input: f, relative });
                }
            }
        } else if input.is_file() {
            let relative = PathBuf::from(input.file_name().unwrap_or_default());
            if pattern.as_ref().is_none_or(|p| p.matches_path(&relative)) {
                out.push(Job {
                    input: input.clone(),
                    relative,
                });
            }
        } else {
            return Err(WalkError::Missing(input.display().to_string()));
        }
    }
    Ok(out)
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>, skip: Option<&Path>) -> Result<(), WalkError> {
    if let Some(s) = skip
        && dir.canonicalize().is_ok_and(|d| d == s)
    {
        return Ok(());
    }
    let entries = std::fs::read_dir(dir).map_err(|source| WalkError::Io {
        path: dir.display().to_string(),
        source,
    })?;
    for e in entries.filter_map(Result::ok) {
        let p = e.path();
        let Ok(kind) = e.file_type() else { continue };
        if kind.is_dir() {
            walk(&p, out, skip)?;
        } else if kind.is_file() {
            out.push(p);
        }
    }
    Ok(())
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
