//! One run at a time into an output folder.
//!
//! Two runs into one folder would each write the summary, the last one's replacing the
//! other's (the record of what failed lost), and share the journal. So a run first creates
//! `DIR/.kokkaku-lock` holding its process id, exclusively, and removes it when it ends; a
//! second run finding the lock of a live process refuses with status 2 before converting
//! anything, and takes over the lock of a process that is gone (killed mid-run). Creating the
//! lock is also the first write into the folder, so a folder that cannot be written to (read
//! only) is said at once, not after every take was converted for nothing.

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The lock's file name in the output folder.
pub(crate) const LOCK_FILE: &str = ".kokkaku-lock";

/// The lock, removed when dropped.
pub(crate) struct Lock(PathBuf);

impl Lock {
    /// Takes the output folder's lock, or says why not.
    pub(crate) fn take(out_dir: &Path) -> miette::Result<Self> {
        let path = out_dir.join(LOCK_FILE);
        // Two tries: the second after removing the lock of a process that is gone.
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let written = writeln!(f, "{}", std::process::id());
                    return match written {
                        Ok(()) => Ok(Lock(path)),
                        Err(e) => {
                            let _ = std::fs::remove_file(&path);
                            Err(cannot_write(out_dir, &e))
                        }
                    };
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder = holder.trim();
                    if super::another_process_alive(holder) {
                        let help = format!(
                            "wait for it to end, or give another output folder; if no such run \
                             is going, remove {}",
                            crate::input::shown(&path)
                        );
                        return Err(miette::miette!(
                            code = "kokkaku::convert::busy",
                            help = help,
                            "{}: another kokkaku run (process {holder}) is writing into this \
                             output folder",
                            crate::input::shown(out_dir)
                        ));
                    }
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(cannot_write(out_dir, &e)),
            }
        }
        Err(miette::miette!(
            code = "kokkaku::convert::busy",
            "{}: cannot take the output folder's lock {}",
            crate::input::shown(out_dir),
            crate::input::shown(&path)
        ))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn cannot_write(out_dir: &Path, e: &std::io::Error) -> miette::Report {
    miette::miette!(
        code = "kokkaku::convert::io",
        "{}: cannot write into the output folder: {e}",
        crate::input::shown(out_dir)
    )
}
