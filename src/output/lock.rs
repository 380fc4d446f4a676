//! An exclusive lock on a destination folder: the file `.NAME.kinshape-lock`
//! beside it, created exclusively and holding `PID START` (see
//! [`super::names`]).
//!
//! A lock is stale, and taken over, when the process it names is gone or
//! its id now belongs to another program (another start time), when it is
//! garbled, or when it is empty for more than [`EMPTY_GRACE`] (a live run
//! writes its id right after creating it). Taking over renames the stale
//! file aside and checks it is the very file judged stale (same inode), so
//! two runs that find one stale lock cannot both take it. A stale lock
//! means a run died holding it: the caller then removes that run's
//! temporaries and staging folders.

use std::fs;
use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::time::Duration;

use super::destination::{open_new, parent_of};
use super::names::{self, Owner};
use super::registry::{self, Kind};
use crate::error::{Error, Result};

/// How long an empty lock is taken for one being written.
const EMPTY_GRACE: Duration = Duration::from_secs(2);

/// What a lock file says.
enum Holder {
    /// Gone already: try again.
    Missing,
    /// A live run.
    Alive(Owner),
    /// Stale: the inode to take over.
    Stale(u64),
}

/// A held lock, released on drop.
pub(super) struct Lock {
    path: PathBuf,
    inode: u64,
}

#[cfg(unix)]
fn inode(meta: &fs::Metadata) -> u64 {
    std::os::unix::fs::MetadataExt::ino(meta)
}

#[cfg(not(unix))]
fn inode(_: &fs::Metadata) -> u64 {
    0
}

impl Lock {
    /// Lock the folder `dir`; also says whether a stale lock was taken over.
    pub(super) fn take(dir: &Path) -> Result<(Lock, bool)> {
        Lock::at(parent_of(dir).join(names::lock(dir)), dir)
    }

    /// Take the lock file `path`, guarding writes into `dir`.
    pub(super) fn at(path: PathBuf, dir: &Path) -> Result<(Lock, bool)> {
        let mut stale = false;
        for _ in 0..4 {
            let created = registry::create(&path, Kind::File, |p| {
                let mut file = open_new(p)?;
                let written = file.write_all(Owner::me().tag().as_bytes());
                if written.is_err() {
                    let _ = fs::remove_file(p);
                }
                written.and_then(|()| file.metadata())
            });
            let err = match created {
                Ok(meta) => {
                    let inode = inode(&meta);
                    return Ok((Lock { path, inode }, stale));
                }
                Err(e) => e,
            };
            if err.kind() != std::io::ErrorKind::AlreadyExists {
                return Err(Error::io(dir.display(), &err));
            }
            match holder(&path) {
                Holder::Missing => {}
                Holder::Alive(owner) => return Err(busy(dir, &path, owner)),
                Holder::Stale(ino) => {
                    take_over(&path, ino).map_err(|owner| busy(dir, &path, owner))?;
                    stale = true;
                }
            }
        }
        Err(Error::input(
            dir.display().to_string(),
            "",
            "could not lock the output folder (other runs keep taking it)",
        ))
    }
}

fn busy(dir: &Path, lock: &Path, owner: Owner) -> Error {
    Error::input(
        dir.display().to_string(),
        "",
        format!(
            "another kinshape run (process {}) is writing into this folder; wait for it or choose another with -o (if no run is active, delete {})",
            owner.pid(),
            lock.display()
        ),
    )
}

/// Read a lock without following a link or blocking on a FIFO.
fn holder(path: &Path) -> Holder {
    let deadline = std::time::Instant::now() + EMPTY_GRACE;
    loop {
        let Ok(meta) = fs::symlink_metadata(path) else {
            return Holder::Missing;
        };
        if !meta.file_type().is_file() {
            return Holder::Stale(inode(&meta));
        }
        let mut text = String::new();
        let read = open_existing(path).and_then(|f| f.take(64).read_to_string(&mut text));
        if read.is_err() {
            return Holder::Stale(inode(&meta));
        }
        let young = meta
            .modified()
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_none_or(|age| age < EMPTY_GRACE);
        match Owner::parse(&text) {
            Some(owner) if owner.is_alive() => return Holder::Alive(owner),
            Some(_) => return Holder::Stale(inode(&meta)),
            None if text.is_empty() && young && std::time::Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(20));
            }
            None => return Holder::Stale(inode(&meta)),
        }
    }
}

fn open_existing(path: &Path) -> std::io::Result<fs::File> {
    let mut options = fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        options.custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK);
    }
    options.open(path)
}

/// Move the stale lock (inode `ino`) aside and delete it; if another run
/// replaced it in the meantime, put that run's lock back and name it.
fn take_over(path: &Path, ino: u64) -> std::result::Result<(), Owner> {
    let aside = parent_of(path).join(names::temporary(path));
    let moved = registry::create(&aside, Kind::File, |a| fs::rename(path, a));
    if moved.is_err() {
        return Ok(()); // Gone already (another run took it over): try again.
    }
    let same = fs::symlink_metadata(&aside).is_ok_and(|m| inode(&m) == ino);
    if !same {
        // A fresh lock of a live run: restore it unless yet another exists.
        let owner = fs::read_to_string(&aside)
            .ok()
            .and_then(|t| Owner::parse(&t))
            .unwrap_or(Owner::me());
        if fs::hard_link(&aside, path).is_err() && fs::symlink_metadata(path).is_err() {
            let _ = fs::rename(&aside, path);
        }
        registry::remove(&aside, Kind::File);
        registry::forget(&aside);
        return Err(owner);
    }
    registry::remove(&aside, Kind::File);
    registry::forget(&aside);
    Ok(())
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Only our own lock: never one another run took over meanwhile.
        if fs::symlink_metadata(&self.path).is_ok_and(|m| inode(&m) == self.inode) {
            let _ = fs::remove_file(&self.path);
        }
        registry::forget(&self.path);
    }
}
