//! The lock a running batch holds on its folder (`DIR/.kinshape-batch.lock`),
//! so two batches into one folder cannot both run: the second is refused
//! before it designs anything, and the table is written under the lock.
//!
//! The lock file holds the holder's process id and its start time (field
//! 22 of `/proc/PID/stat`, clock ticks since boot), so a lock left by a
//! killed run is told apart from a live one even when its process id has
//! been reused by another program; an empty or garbled lock file older than
//! a few seconds (a run killed while writing it) is stale too. A stale lock
//! is taken over. Where `/proc` does not exist, a lock is trusted until
//! deleted by hand (the message says which file).

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A held batch lock, released on drop.
#[derive(Debug)]
pub struct BatchLock {
    path: PathBuf,
}

/// Start time of process `pid` in clock ticks since boot, if known.
fn start_time(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces.
    let after = &stat[stat.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

/// Whether the lock's holder (`pid start`) is still running.
fn holder_alive(text: &str, path: &Path) -> bool {
    let mut parts = text.split_whitespace();
    let (pid, start) = (
        parts.next().and_then(|p| p.parse::<u32>().ok()),
        parts.next().and_then(|s| s.parse::<u64>().ok()),
    );
    match (pid, start) {
        (Some(pid), Some(start)) if Path::new("/proc").is_dir() => start_time(pid) == Some(start),
        (Some(_), Some(_)) => true,
        // Being written this instant, or left by a run killed while writing it.
        _ => std::fs::metadata(path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_none_or(|age| age.as_secs() < 5),
    }
}

impl BatchLock {
    /// Take the lock on batch folder `dir` (which exists).
    pub fn take(dir: &Path) -> Result<BatchLock> {
        let path = dir.join(super::names::LOCK);
        let pid = std::process::id();
        let me = format!("{pid} {}\n", start_time(pid).unwrap_or(0));
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    f.write_all(me.as_bytes())
                        .map_err(|e| Error::io(path.display(), &e))?;
                    return Ok(BatchLock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    if holder_alive(&holder, &path) {
                        return Err(Error::input(
                            dir.display().to_string(),
                            "",
                            format!(
                                "another kinshape batch (process {}) is running into this folder; wait for it or choose another with -o (if none is running, delete {})",
                                holder.split_whitespace().next().unwrap_or("?"),
                                path.display()
                            ),
                        ));
                    }
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(Error::io(path.display(), &e)),
            }
        }
        Err(Error::input(
            dir.display().to_string(),
            "",
            "could not lock the batch folder",
        ))
    }
}

impl Drop for BatchLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_live_holder_is_told_from_a_dead_or_reused_one() {
        let dir = std::env::temp_dir().join(format!("kinshape-lock-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let lock = BatchLock::take(&dir).unwrap();
        assert!(
            BatchLock::take(&dir).is_err(),
            "held: a second take is refused"
        );
        drop(lock);
        // This process's id with another start time: a reused id, stale.
        let pid = std::process::id();
        std::fs::write(dir.join(crate::batch::LOCK), format!("{pid} 1\n")).unwrap();
        if Path::new("/proc").is_dir() {
            let taken = BatchLock::take(&dir);
            assert!(taken.is_ok(), "{taken:?}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
