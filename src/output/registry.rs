//! The process-wide list of what a run has created and not yet committed
//! (temporaries, staging folders, locks, folders made on the way), so an
//! interrupt can delete them.
//!
//! A path is registered and created in one critical section under the
//! registry's lock, and [`remove_temporaries`] closes the registry and keeps
//! it locked until the process exits: the signal handler and the writer
//! never race, because after the handler has deleted a staging folder no
//! writer can create anything again (nor rename anything into place).

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// What a registered path is, which says how an interrupt deletes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Kind {
    /// A temporary file or a lock: removed.
    File,
    /// A staging folder: removed with everything in it (no link followed).
    Staging,
    /// A folder made on the way to a destination: removed if empty.
    Folder,
}

struct Registry {
    closed: bool,
    entries: Vec<(PathBuf, Kind)>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    closed: false,
    entries: Vec::new(),
});

fn lock() -> MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

fn interrupted() -> io::Error {
    io::Error::new(io::ErrorKind::Interrupted, "interrupted")
}

/// Register `path` and run `create` (which makes it) under the registry's
/// lock; the path is forgotten again if `create` fails. Refused once the
/// registry is closed.
pub(super) fn create<T>(
    path: &Path,
    kind: Kind,
    create: impl FnOnce(&Path) -> io::Result<T>,
) -> io::Result<T> {
    let mut registry = lock();
    if registry.closed {
        return Err(interrupted());
    }
    registry.entries.push((path.to_path_buf(), kind));
    let result = create(path);
    if result.is_err() {
        registry.entries.pop();
    }
    result
}

/// Run `step` (a creation inside a registered staging folder) under the
/// registry's lock, refused once the registry is closed.
pub(super) fn guarded<T>(step: impl FnOnce() -> io::Result<T>) -> io::Result<T> {
    let registry = lock();
    if registry.closed {
        return Err(interrupted());
    }
    step()
}

/// Stop tracking `path` (committed, or deleted by its owner).
pub(super) fn forget(path: &Path) {
    lock().entries.retain(|(p, _)| p != path);
}

/// Rename the registered `from` to `to` under the registry's lock, so an
/// interrupt sees it either complete in place or still registered.
pub(super) fn commit(from: &Path, to: &Path) -> io::Result<()> {
    let mut registry = lock();
    if registry.closed {
        return Err(interrupted());
    }
    fs::rename(from, to)?;
    registry.entries.retain(|(p, _)| p != from);
    Ok(())
}

/// Delete `path` as its kind says, never following a symbolic link.
pub(super) fn remove(path: &Path, kind: Kind) {
    let Ok(meta) = fs::symlink_metadata(path) else {
        return;
    };
    let _ = match (kind, meta.is_dir()) {
        (Kind::Staging, true) => fs::remove_dir_all(path),
        (Kind::Folder, true) => fs::remove_dir(path),
        (_, false) => fs::remove_file(path),
        (Kind::File, true) => Ok(()),
    };
}

/// The registry, closed and locked: held by the signal handler until the
/// process exits, so no file is created or renamed into place meanwhile.
pub struct Interrupted {
    _registry: MutexGuard<'static, Registry>,
}

/// Delete every registered temporary, staging folder, lock and folder made
/// on the way (newest first), and close the registry. Called by the command
/// line's signal handler, which holds the returned guard until it exits.
pub fn remove_temporaries() -> Interrupted {
    let mut registry = lock();
    registry.closed = true;
    for (path, kind) in registry.entries.drain(..).rev() {
        remove(&path, kind);
    }
    Interrupted {
        _registry: registry,
    }
}
