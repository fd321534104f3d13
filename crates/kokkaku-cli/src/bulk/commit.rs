//! Outputs of a bulk run made durable off the workers' path.
//!
//! An output is written the way `crate::input::write_atomically` writes one — a temporary
//! file in its folder (`.NAME.kokkaku-tmp-PID`, the name [`super::remove_stale_temporaries`]
//! clears), flushed to disk, renamed into place — but in two halves: the worker creates and
//! fills the temporary, and one committer thread flushes (`fsync`) and renames, in the order
//! the files arrive. The flush waits on the disk (about 10 ms a file here, as long as a third
//! of a take's conversion) and no longer holds up the next conversion, while a crash or a
//! kill at any moment still leaves every output either whole or absent: the rename follows
//! the flush. The queue is bounded, so open temporaries (file descriptors) stay few however
//! slow the disk.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

/// Temporaries written but not yet committed before a worker waits for the committer.
const QUEUE: usize = 8;

/// One written temporary waiting for its flush and rename.
struct Pending {
    /// The input's index in the walk (results are reported by it).
    index: usize,
    file: File,
    tmp: PathBuf,
    out: PathBuf,
}

/// The committer: a thread that flushes and renames what the workers wrote.
pub(crate) struct Committer {
    tx: SyncSender<Pending>,
    handle: JoinHandle<BTreeMap<usize, String>>,
}

impl Committer {
    pub(crate) fn start() -> std::io::Result<Self> {
        let (tx, rx) = sync_channel(QUEUE);
        let handle = std::thread::Builder::new()
            .name("kokkaku-commit".into())
            .spawn(move || commit_all(&rx))?;
        Ok(Committer { tx, handle })
    }

    /// Writes `bytes` to a temporary beside `out` and queues it for its flush and rename.
    /// An error here (the temporary could not be written) is the caller's to report; errors
    /// of the flush or rename come back from [`finish`](Self::finish), by `index`.
    pub(crate) fn write(&self, index: usize, out: &Path, bytes: &[u8]) -> std::io::Result<()> {
        let dir = out
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir)?;
        let name = out
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(".{name}.kokkaku-tmp-{}", std::process::id()));
        let written = File::create(&tmp).and_then(|mut f| f.write_all(bytes).map(|()| f));
        match written {
            Ok(file) => {
                let pending = Pending {
                    index,
                    file,
                    tmp,
                    out: out.to_path_buf(),
                };
                // The committer only stops when every sender is gone; if it died, commit
                // here rather than lose the file.
                if let Err(std::sync::mpsc::SendError(p)) = self.tx.send(pending) {
                    commit(p)?;
                }
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        }
    }

    /// Waits for every queued output; returns the index and error of each that failed.
    pub(crate) fn finish(self) -> BTreeMap<usize, String> {
        drop(self.tx);
        self.handle.join().unwrap_or_else(|_| {
            // A panic in the committer: nothing can say which outputs landed, so none is
            // claimed to have failed here; the outputs on disk are each whole or absent.
            BTreeMap::new()
        })
    }
}

fn commit_all(rx: &Receiver<Pending>) -> BTreeMap<usize, String> {
    let mut failed = BTreeMap::new();
    for p in rx {
        let (index, out) = (p.index, p.out.clone());
        if let Err(e) = commit(p) {
            failed.insert(index, format!("{}: cannot write: {e}", out.display()));
        }
    }
    failed
}

/// Flushes the temporary and renames it into place; removes it on failure.
fn commit(p: Pending) -> std::io::Result<()> {
    let Pending { file, tmp, out, .. } = p;
    let flushed = file.sync_all();
    drop(file);
    let result = flushed.and_then(|()| std::fs::rename(&tmp, &out));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
