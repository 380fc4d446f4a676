//! Every command's output, written one way: the files are computed first and
//! held, then published together, so a failed or interrupted run leaves
//! nothing half-written and two runs into one folder cannot mix.
//!
//! An [`Output`] is either a folder (`-o DIR`) or a set of loose files
//! (`export --dxf A --svg B`, `shape -o FILE`). Publishing:
//!
//! 1. takes an exclusive lock beside each destination folder
//!    (`.NAME.kinshape-lock`, created with `O_EXCL`; a lock whose process is
//!    gone is stale and taken over), so a concurrent run into the same folder
//!    fails with a clear message instead of mixing its files in;
//! 2. checks the folder rule again under the lock (a folder that holds files
//!    is refused without `--force`) and that no destination is a directory;
//! 3. writes every file to a temporary in its destination's file system,
//!    then moves them into place: a new folder is staged whole
//!    (`.NAME.kinshape-staging-PID`) and renamed in one step; into an
//!    existing folder (`--force`) or for loose files, each file is renamed
//!    over its old version only after every temporary is complete.
//!
//! Every temporary, staging folder and lock is listed in a process-wide
//! registry while it exists; [`remove_temporaries`] deletes them, and the
//! command line calls it from its SIGINT/SIGTERM handler before exiting, so
//! an interrupted run leaves no trace. Folders the run had to create are
//! removed again if publishing fails: no empty output folders.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Error, Result};

/// Paths to delete if the process is interrupted (temporaries, staging
/// folders, locks). Held while a rename commits a file, so an interrupt sees
/// each file either complete in place or still temporary.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn registry() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner())
}

fn register(path: &Path) {
    registry().push(path.to_path_buf());
}

fn deregister(path: &Path) {
    registry().retain(|p| p != path);
}

/// Delete a temporary file or a staging folder, if it is still there.
fn remove_path(p: &Path) {
    if p.is_dir() {
        let _ = fs::remove_dir_all(p);
    } else {
        let _ = fs::remove_file(p);
    }
}

/// Delete every registered temporary, staging folder and lock. Called by the
/// command line's signal handler; it keeps the registry locked afterwards,
/// so no rename can commit a file while the process exits.
pub fn remove_temporaries() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    let mut list = registry();
    for p in list.drain(..).rev() {
        remove_path(&p);
    }
    list
}

/// Whether a folder holds files (or anything at all).
pub fn is_busy(dir: &Path) -> Result<bool> {
    Ok(fs::read_dir(dir)
        .map_err(|e| Error::io(dir.display(), &e))?
        .next()
        .is_some())
}

/// The folder rule, checked before any work and again under the lock.
fn check_folder(dir: &Path, force: bool) -> Result<()> {
    match fs::symlink_metadata(dir) {
        Err(_) => Ok(()),
        Ok(m) if !m.is_dir() && !fs::metadata(dir).is_ok_and(|m| m.is_dir()) => {
            Err(Error::input(
                dir.display().to_string(),
                "",
                "exists and is not a folder; choose a folder with -o",
            ))
        }
        Ok(_) if !force && is_busy(dir)? => Err(Error::input(
            dir.display().to_string(),
            "",
            "output folder exists and is not empty; choose another with -o or pass --force to overwrite its files",
        )),
        Ok(_) => Ok(()),
    }
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into())
}

/// An exclusive lock on a destination folder, released on drop.
struct Lock {
    path: PathBuf,
}

impl Lock {
    fn take(dir: &Path) -> Result<Lock> {
        let path = parent_of(dir).join(format!(".{}.kinshape-lock", file_name(dir)));
        for _ in 0..2 {
            register(&path);
            match fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let _ = write!(f, "{}", std::process::id());
                    return Ok(Lock { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    deregister(&path);
                    let holder = fs::read_to_string(&path).unwrap_or_default();
                    let alive = holder
                        .trim()
                        .parse::<u32>()
                        .map_or(true, |pid| Path::new(&format!("/proc/{pid}")).exists());
                    if alive {
                        return Err(Error::input(
                            dir.display().to_string(),
                            "",
                            format!(
                                "another kinshape run (process {}) is writing into this folder; wait for it or choose another with -o (if no run is active, delete {})",
                                holder.trim(),
                                path.display()
                            ),
                        ));
                    }
                    // The holder is gone (killed): the lock is stale.
                    let _ = fs::remove_file(&path);
                }
                Err(e) => {
                    deregister(&path);
                    return Err(Error::io(dir.display(), &e));
                }
            }
        }
        Err(Error::input(
            dir.display().to_string(),
            "",
            "could not lock the output folder",
        ))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = fs::remove_file(&self.path);
        deregister(&self.path);
    }
}

/// Folders created on the way to a destination, removed again (if still
/// empty) unless the publication succeeds.
#[derive(Default)]
struct Created {
    dirs: Vec<PathBuf>,
    keep: bool,
}

impl Created {
    /// `create_dir_all`, remembering which folders it made.
    fn ensure(&mut self, dir: &Path) -> Result<()> {
        let mut missing = Vec::new();
        let mut at = dir.to_path_buf();
        while !at.as_os_str().is_empty() && !at.exists() {
            missing.push(at.clone());
            match at.parent() {
                Some(p) => at = p.to_path_buf(),
                None => break,
            }
        }
        for d in missing.into_iter().rev() {
            fs::create_dir(&d).map_err(|e| Error::io(d.display(), &e))?;
            self.dirs.push(d);
        }
        Ok(())
    }
}

impl Drop for Created {
    fn drop(&mut self) {
        if !self.keep {
            for d in self.dirs.iter().rev() {
                let _ = fs::remove_dir(d);
            }
        }
    }
}

/// Write `bytes` to a new registered temporary `path`.
fn write_temporary(path: &Path, bytes: &[u8]) -> Result<()> {
    register(path);
    let result = (|| {
        let mut file = fs::File::create(path)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    result.map_err(|e| Error::io(path.display(), &e))
}

/// Rename a registered temporary into place, under the registry's lock.
fn commit(from: &Path, to: &Path) -> Result<()> {
    let mut list = registry();
    let result = fs::rename(from, to).map_err(|e| Error::io(to.display(), &e));
    if result.is_ok() {
        list.retain(|p| p != from);
    }
    result
}

/// Removes registered temporaries that are still there when dropped.
struct Temporaries(Vec<PathBuf>);

impl Drop for Temporaries {
    fn drop(&mut self) {
        for p in &self.0 {
            remove_path(p);
            deregister(p);
        }
    }
}

/// Where a command's files go, held until [`Output::publish`].
#[derive(Debug)]
pub struct Output {
    folder: Option<PathBuf>,
    force: bool,
    files: Vec<(PathBuf, Vec<u8>)>,
}

impl Output {
    /// Files inside the folder `dir`; refuses at once (before any work) a
    /// folder that holds files unless `force`, or a path that is a file.
    pub fn folder(dir: &Path, force: bool) -> Result<Output> {
        check_folder(dir, force)?;
        Ok(Output {
            folder: Some(dir.to_path_buf()),
            force,
            files: Vec::new(),
        })
    }

    /// Loose files, each at its own path (replaced if it exists).
    pub fn files() -> Output {
        Output {
            folder: None,
            force: true,
            files: Vec::new(),
        }
    }

    /// The folder, if this is one.
    pub fn dir(&self) -> Option<&Path> {
        self.folder.as_deref()
    }

    /// Add a file: a path relative to the folder (subfolders allowed), or
    /// any path for loose files. A later file of the same name replaces it.
    pub fn add(&mut self, name: impl AsRef<Path>, bytes: impl Into<Vec<u8>>) {
        let name = name.as_ref().to_path_buf();
        let bytes = bytes.into();
        match self.files.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = bytes,
            None => self.files.push((name, bytes)),
        }
    }

    /// Take out the bytes of the file `name` (for a caller that wants one
    /// file of a command's set, such as report.html, without writing them).
    pub fn take(&mut self, name: impl AsRef<Path>) -> Option<Vec<u8>> {
        let at = self.files.iter().position(|(n, _)| n == name.as_ref())?;
        Some(self.files.remove(at).1)
    }

    /// The names added so far, in order.
    pub fn names(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|(n, _)| n.as_path())
    }

    /// Write everything, or nothing: see the module documentation.
    pub fn publish(self) -> Result<()> {
        match self.folder.clone() {
            Some(dir) => self.publish_folder(&dir),
            None => publish_in_place(&self.files, None),
        }
    }

    fn publish_folder(self, dir: &Path) -> Result<()> {
        let mut created = Created::default();
        created.ensure(&parent_of(dir))?;
        let _lock = Lock::take(dir)?;
        check_folder(dir, self.force)?;
        if dir.exists() {
            let placed: Vec<(PathBuf, Vec<u8>)> = self
                .files
                .into_iter()
                .map(|(n, b)| (dir.join(n), b))
                .collect();
            publish_in_place(&placed, Some(&mut created))?;
        } else {
            // A new folder: staged whole, then renamed into place at once.
            let staging = parent_of(dir).join(format!(
                ".{}.kinshape-staging-{}",
                file_name(dir),
                std::process::id()
            ));
            let _ = fs::remove_dir_all(&staging);
            register(&staging);
            let guard = Temporaries(vec![staging.clone()]);
            fs::create_dir(&staging).map_err(|e| Error::io(staging.display(), &e))?;
            for (name, bytes) in &self.files {
                let path = staging.join(name);
                fs::create_dir_all(parent_of(&path)).map_err(|e| Error::io(dir.display(), &e))?;
                fs::write(&path, bytes).map_err(|e| Error::io(dir.join(name).display(), &e))?;
            }
            commit(&staging, dir)?;
            drop(guard);
        }
        created.keep = true;
        Ok(())
    }
}

/// Write every file to a temporary beside it, then rename them all into
/// place. Inside an output folder (`created` given) missing subfolders are
/// made; loose files need their folders to exist.
fn publish_in_place(files: &[(PathBuf, Vec<u8>)], mut created: Option<&mut Created>) -> Result<()> {
    for (path, _) in files {
        if path.is_dir() {
            return Err(Error::input(
                path.display().to_string(),
                "",
                "is a folder; an output file cannot replace it (nothing was written)",
            ));
        }
        let parent = parent_of(path);
        if created.is_none() && !parent.is_dir() {
            return Err(Error::input(
                path.display().to_string(),
                "",
                format!(
                    "folder {} does not exist; create it first (nothing was written)",
                    parent.display()
                ),
            ));
        }
    }
    let mut temporaries = Temporaries(Vec::new());
    let mut moves = Vec::new();
    for (path, bytes) in files {
        if let Some(c) = created.as_deref_mut() {
            c.ensure(&parent_of(path))?;
        }
        let tmp = parent_of(path).join(format!(
            ".{}.kinshape-{}.tmp",
            file_name(path),
            std::process::id()
        ));
        temporaries.0.push(tmp.clone());
        write_temporary(&tmp, bytes).map_err(|e| match e {
            Error::Io { message, .. } => Error::Io {
                path: path.display().to_string(),
                message: format!("{message} (nothing was written)"),
            },
            other => other,
        })?;
        moves.push((tmp, path.clone()));
    }
    for (tmp, path) in &moves {
        commit(tmp, path)?;
    }
    temporaries.0.clear();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("kinshape-output-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_new_folder_appears_whole_with_no_temporaries_left() {
        let root = scratch("new");
        let dir = root.join("a/b/run");
        let mut out = Output::folder(&dir, false).unwrap();
        out.add("x.txt", "1");
        out.add("sub/y.txt", "2");
        out.publish().unwrap();
        assert_eq!(fs::read_to_string(dir.join("x.txt")).unwrap(), "1");
        assert_eq!(fs::read_to_string(dir.join("sub/y.txt")).unwrap(), "2");
        let siblings: Vec<_> = fs::read_dir(root.join("a/b")).unwrap().collect();
        assert_eq!(siblings.len(), 1, "only the folder, no lock or staging");
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_busy_folder_is_refused_without_force_and_replaced_with_it() {
        let root = scratch("busy");
        fs::create_dir_all(&root).unwrap();
        fs::write(root.join("x.txt"), "old").unwrap();
        assert!(Output::folder(&root, false).is_err());
        let mut out = Output::folder(&root, true).unwrap();
        out.add("x.txt", "new");
        out.publish().unwrap();
        assert_eq!(fs::read_to_string(root.join("x.txt")).unwrap(), "new");
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_destination_that_is_a_folder_stops_everything_before_any_write() {
        let root = scratch("dirclash");
        fs::create_dir_all(root.join("summary.json")).unwrap();
        fs::write(root.join("trajectory.csv"), "old").unwrap();
        let mut out = Output::folder(&root, true).unwrap();
        out.add("trajectory.csv", "new");
        out.add("summary.json", "{}");
        assert!(out.publish().is_err());
        assert_eq!(
            fs::read_to_string(root.join("trajectory.csv")).unwrap(),
            "old"
        );
        let names: Vec<_> = fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 2, "no temporaries left: {names:?}");
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn loose_files_are_all_written_or_none() {
        let root = scratch("loose");
        fs::create_dir_all(&root).unwrap();
        let mut out = Output::files();
        out.add(root.join("ok.dxf"), "dxf");
        out.add(root.join("missing/dir/x.svg"), "svg");
        let e = out.publish().unwrap_err().to_string();
        assert!(e.contains("does not exist"), "{e}");
        assert!(!root.join("ok.dxf").exists());
        assert!(!root.join("missing").exists());
        // A write that fails part-way (a path under a file) leaves nothing either.
        fs::write(root.join("file"), "").unwrap();
        let mut out = Output::files();
        out.add(root.join("ok.dxf"), "dxf");
        out.add(root.join("file"), "replaced");
        out.add(root.join("ro/x.stl"), "stl");
        fs::create_dir_all(root.join("ro")).unwrap();
        fs::create_dir_all(root.join("ro/x.stl")).unwrap();
        assert!(out.publish().is_err());
        assert!(!root.join("ok.dxf").exists());
        assert_eq!(fs::read_to_string(root.join("file")).unwrap(), "");
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_held_lock_refuses_a_second_writer_and_a_stale_one_is_taken_over() {
        let root = scratch("lock");
        fs::create_dir_all(&root).unwrap();
        let dir = root.join("run");
        let held = Lock::take(&dir).unwrap();
        assert!(Lock::take(&dir).is_err());
        drop(held);
        // A lock left by a process that no longer exists.
        fs::write(root.join(".run.kinshape-lock"), "4294967295").unwrap();
        let mut out = Output::folder(&dir, false).unwrap();
        out.add("x", "1");
        out.publish().unwrap();
        assert!(!root.join(".run.kinshape-lock").exists());
        let _ = fs::remove_dir_all(&root);
    }
}
