//! Outputs of a bulk run made durable off the workers' path.
//!
//! An output is written the way `crate::input::write_atomically` writes one — a temporary
//! file in its folder (`.NAME.kokkaku-tmp-PID`, the name [`super::remove_stale_temporaries`]
//! clears), flushed to disk, renamed into place — but in two halves: the worker creates and
//! fills the temporary, and a few committer threads flush (`fsync`) and rename. The flush
//! waits on the disk (10–25 ms for a BVH of a few MB here, as long as a whole take's
//! conversion) and no longer holds up the next conversion, while a crash or a kill at any
//! moment still leaves every output either whole or absent: the rename follows the flush.
//! One committer was the bottleneck with two workers (600 flushes in a row, ~15 s); several
//! let the file system join concurrent flushes into one journal commit. The queue is
//! bounded, so open temporaries (file descriptors) stay few however slow the disk. Which
//! output lands first does not matter: each is its own file, and results go by index.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Temporaries written but not yet committed before a worker waits for the committers.
const QUEUE: usize = 8;

/// Committer threads: flushes wait on the disk, not the CPU, so more than the cores.
const COMMITTERS: usize = 4;

/// One written temporary waiting for its flush and rename.
struct Pending {
    /// The input's index in the walk (results are reported by it).
    index: usize,
    file: File,
    tmp: PathBuf,
    out: PathBuf,
}

/// The committers: threads that flush and rename what the workers wrote.
pub(crate) struct Committer {
    tx: SyncSender<Pending>,
    handles: Vec<JoinHandle<BTreeMap<usize, String>>>,
}

impl Committer {
    pub(crate) fn start() -> std::io::Result<Self> {
        let (tx, rx) = sync_channel(QUEUE);
        let rx = Arc::new(Mutex::new(rx));
        let handles = (0..COMMITTERS)
            .map(|i| {
                let rx = Arc::clone(&rx);
                std::thread::Builder::new()
                    .name(format!("kokkaku-commit-{i}"))
                    .spawn(move || commit_all(&rx))
            })
            .collect::<std::io::Result<Vec<_>>>()?;
        Ok(Committer { tx, handles })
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
        let tmp = crate::input::temporary_beside(dir, out);
        let written = File::create(&tmp).and_then(|mut f| f.write_all(bytes).map(|()| f));
        match written {
            Ok(file) => {
                let pending = Pending {
                    index,
                    file,
                    tmp,
                    out: out.to_path_buf(),
                };
                // The committers only stop when every sender is gone; if they all died,
                // commit here rather than lose the file.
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
        let mut failed = BTreeMap::new();
        for handle in self.handles {
            // A panic in a committer: nothing can say which of its outputs landed, so none
            // is claimed to have failed here; the outputs on disk are each whole or absent.
            failed.extend(handle.join().unwrap_or_default());
        }
        failed
    }
}

fn commit_all(rx: &Mutex<Receiver<Pending>>) -> BTreeMap<usize, String> {
    let mut failed = BTreeMap::new();
    loop {
        // The lock is held only to take the next temporary, never across a flush.
        let next = match rx.lock() {
            Ok(rx) => rx.recv(),
            Err(poisoned) => poisoned.into_inner().recv(),
        };
        let Ok(p) = next else { break };
        let (index, out) = (p.index, p.out.clone());
        if let Err(e) = commit(p) {
            failed.insert(
                index,
                format!("cannot write {}: {e}", crate::input::shown(&out)),
            );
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
