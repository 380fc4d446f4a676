//! Every command's output, written one way: the files are computed first and
//! held, then published together, so a failed or interrupted run leaves
//! nothing half-written, two runs into one folder cannot mix, and nothing
//! planted in the target folder can redirect a write.
//!
//! An [`Output`] is either a folder (`-o DIR`) or a set of loose files
//! (`export --dxf A --svg B`, `shape -o FILE`). Publishing:
//!
//! 1. refuses two outputs that resolve to one file (`--dxf P --svg P`,
//!    or `P` and `./P`), before anything is written;
//! 2. takes an exclusive lock beside each destination folder (see
//!    `src/output/lock.rs`: it holds the process id and start time, so a
//!    lock left by a dead run, or whose id now belongs to another program,
//!    or that is empty or garbled, is taken over), so a concurrent run into
//!    the same folder fails with a clear message instead of mixing its files
//!    in; a run that takes over a stale lock removes the dead run's
//!    temporaries and staging folders for that destination;
//! 3. checks the destinations again under the lock, without following a
//!    link or opening anything: a folder that holds files is refused without
//!    `--force`; an output path (file or folder, or a folder inside the output
//!    folder) that is a symbolic link, a device, a FIFO or a socket is refused
//!    (exit 2), and a file destination must not be a folder;
//! 4. writes every file to a temporary in its destination's folder, then
//!    moves them into place: a new folder is staged whole and renamed in one
//!    step; into an existing folder (`--force`) or for loose files, each file
//!    is renamed over its old version only after every temporary is
//!    complete (a rename replaces a name, it never writes through a link).
//!
//! Temporaries and staging folders have unpredictable names and are created
//! exclusively (`O_CREAT | O_EXCL | O_NOFOLLOW`, `mkdir`), so a link planted
//! beside a destination can neither be guessed nor followed (names in
//! `src/output/names.rs`). What is already at a destination when the run
//! publishes is checked, not trusted; a process that swaps a checked folder
//! for a link in the instant between the check and the write is not guarded
//! against (that needs folder handles and `openat`), but a final rename or
//! exclusive create never follows a link.
//!
//! Every temporary, staging folder, lock and folder made on the way is
//! registered before it is created (`src/output/registry.rs`);
//! [`remove_temporaries`] deletes them and stops every further write, and
//! the command line calls it from its SIGINT/SIGTERM handler before
//! exiting, so an interrupted run leaves no trace. Folders the run had to
//! create are removed again if publishing fails: no empty output folders.
//! Loose files have no lock; publishing them removes the dead runs'
//! temporaries beside each of them.

mod destination;
mod lock;
mod names;
mod registry;

use std::collections::HashMap;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

pub use registry::{remove_temporaries, Interrupted};

use crate::error::{Error, Result};
pub use destination::is_busy;
use destination::{open_new, parent_of, Node};
use lock::Lock;
use registry::Kind;

/// An exclusive lock held by this run on a lock file of the caller's
/// choosing (a batch's lock inside its folder), with the rules of every
/// output lock: it holds the process id and start time, a stale, reused,
/// empty or garbled lock is taken over, and an interrupt removes it.
/// Released on drop.
pub struct HeldLock {
    _lock: Lock,
    stale: bool,
}

impl HeldLock {
    /// Take the lock file `path`, guarding writes into the folder `dir`
    /// (named in the message when another live run holds it).
    pub fn take(path: &Path, dir: &Path) -> Result<HeldLock> {
        let (lock, stale) = Lock::at(path.to_path_buf(), dir)?;
        Ok(HeldLock { _lock: lock, stale })
    }

    /// Whether a stale lock (a dead run's) was taken over.
    pub fn was_stale(&self) -> bool {
        self.stale
    }
}

/// Create, registered, a fresh uniquely named path (`name` makes a new
/// candidate each call) with `create`, retrying a name that exists.
fn create_unique<T>(
    name: impl Fn() -> PathBuf,
    kind: Kind,
    create: impl Fn(&Path) -> std::io::Result<T>,
) -> std::io::Result<(PathBuf, T)> {
    let mut last = None;
    for _ in 0..8 {
        let path = name();
        match registry::create(&path, kind, &create) {
            Ok(made) => return Ok((path, made)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary name")))
}

/// A failed write of `path`, said to have changed nothing.
fn unwritten(path: &Path, e: &std::io::Error) -> Error {
    Error::Io {
        path: path.display().to_string(),
        message: format!("{e} (nothing was written)"),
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
    /// `create_dir_all`, remembering (and registering) which folders it made.
    fn ensure(&mut self, dir: &Path) -> Result<()> {
        let mut missing = Vec::new();
        let mut at = destination::clean(dir);
        while !at.as_os_str().is_empty() && Node::at(&at) == Node::Missing {
            missing.push(at.clone());
            match at.parent() {
                Some(p) => at = p.to_path_buf(),
                None => break,
            }
        }
        for d in missing.into_iter().rev() {
            registry::create(&d, Kind::Folder, |d| fs::create_dir(d))
                .map_err(|e| Error::io(d.display(), &e))?;
            self.dirs.push(d);
        }
        Ok(())
    }
}

impl Drop for Created {
    fn drop(&mut self) {
        for d in self.dirs.iter().rev() {
            if !self.keep {
                let _ = fs::remove_dir(d);
            }
            registry::forget(d);
        }
    }
}

/// Registered paths removed (as their kind says) if still there when dropped.
struct Temporaries(Vec<(PathBuf, Kind)>);

impl Drop for Temporaries {
    fn drop(&mut self) {
        for (p, kind) in &self.0 {
            registry::remove(p, *kind);
            registry::forget(p);
        }
    }
}

/// One file of an [`Output`].
#[derive(Debug)]
struct Entry {
    name: PathBuf,
    /// What the file is (`dxf`), for the message when two share a path.
    label: Option<String>,
    bytes: Vec<u8>,
}

/// Where a command's files go, held until [`Output::publish`].
#[derive(Debug)]
pub struct Output {
    folder: Option<PathBuf>,
    force: bool,
    files: Vec<Entry>,
}

impl Output {
    /// Files inside the folder `dir`; refuses at once (before any work) a
    /// folder that holds files unless `force`, or a path that is a file, a
    /// link, a device, a FIFO or a socket.
    pub fn folder(dir: &Path, force: bool) -> Result<Output> {
        destination::check_folder(dir, force)?;
        Ok(Output {
            folder: Some(dir.to_path_buf()),
            force,
            files: Vec::new(),
        })
    }

    /// Loose files, each at its own path (replaced if it is a regular file).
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
    /// any path for loose files. Two files that resolve to one destination
    /// make [`Output::publish`] fail, naming both.
    pub fn add(&mut self, name: impl AsRef<Path>, bytes: impl Into<Vec<u8>>) {
        self.files.push(Entry {
            name: name.as_ref().to_path_buf(),
            label: None,
            bytes: bytes.into(),
        });
    }

    /// [`Output::add`], with what the file is (`dxf`) for the message should
    /// another output name the same path.
    pub fn add_labelled(&mut self, label: &str, name: impl AsRef<Path>, bytes: impl Into<Vec<u8>>) {
        self.add(name, bytes);
        if let Some(last) = self.files.last_mut() {
            last.label = Some(label.to_string());
        }
    }

    /// Take out the bytes of the file `name` (for a caller that wants one
    /// file of a command's set, such as report.html, without writing them).
    pub fn take(&mut self, name: impl AsRef<Path>) -> Option<Vec<u8>> {
        let at = self.files.iter().position(|e| e.name == name.as_ref())?;
        Some(self.files.remove(at).bytes)
    }

    /// The names added so far, in order.
    pub fn names(&self) -> impl Iterator<Item = &Path> {
        self.files.iter().map(|e| e.name.as_path())
    }

    /// Write everything, or nothing: see the module documentation.
    pub fn publish(self) -> Result<()> {
        self.check_distinct()?;
        match self.folder.clone() {
            Some(dir) => self.publish_folder(&dir),
            None => {
                let placed: Vec<(PathBuf, &[u8])> = self
                    .files
                    .iter()
                    .map(|e| (e.name.clone(), e.bytes.as_slice()))
                    .collect();
                publish_in_place(&placed, None)
            }
        }
    }

    /// Where entry `e` goes.
    fn destination(&self, e: &Entry) -> PathBuf {
        match &self.folder {
            Some(dir) => dir.join(&e.name),
            None => e.name.clone(),
        }
    }

    /// No two entries resolve to one file (hashed: linear in the entries).
    fn check_distinct(&self) -> Result<()> {
        let mut seen: HashMap<PathBuf, &Entry> = HashMap::with_capacity(self.files.len());
        for e in &self.files {
            if let Some(dir) = &self.folder {
                destination::check_name(dir, &e.name)?;
            }
            let Some(first) = seen.insert(destination::key(&self.destination(e)), e) else {
                continue;
            };
            let what = match (&first.label, &e.label) {
                (Some(a), Some(b)) => format!("the {a} and the {b} output"),
                _ => format!("{} and {}", first.name.display(), e.name.display()),
            };
            return Err(Error::input(
                self.destination(e).display().to_string(),
                "",
                format!("named for two outputs ({what}) that would write one file; give each its own path (nothing was written)"),
            ));
        }
        Ok(())
    }

    fn publish_folder(self, dir: &Path) -> Result<()> {
        let mut created = Created::default();
        created.ensure(&parent_of(dir))?;
        let (_lock, stale) = Lock::take(dir)?;
        destination::check_folder(dir, self.force)?;
        if stale {
            names::sweep(&parent_of(dir), Some(dir));
        }
        if Node::at(dir) == Node::Folder {
            for e in &self.files {
                destination::check_inside(dir, &e.name)?;
            }
            let placed: Vec<(PathBuf, &[u8])> = self
                .files
                .iter()
                .map(|e| (dir.join(&e.name), e.bytes.as_slice()))
                .collect();
            if stale {
                names::sweep(dir, None);
                for (path, _) in &placed {
                    names::sweep(&parent_of(path), Some(path));
                }
            }
            publish_in_place(&placed, Some(&mut created))?;
        } else {
            stage(dir, &self.files)?;
        }
        created.keep = true;
        Ok(())
    }
}

/// A new folder: staged whole beside it, then renamed into place at once.
fn stage(dir: &Path, files: &[Entry]) -> Result<()> {
    let parent = parent_of(dir);
    let (staging, ()) = create_unique(
        || parent.join(names::staging(dir)),
        Kind::Staging,
        |p| fs::create_dir(p),
    )
    .map_err(|e| unwritten(dir, &e))?;
    let guard = Temporaries(vec![(staging.clone(), Kind::Staging)]);
    for e in files {
        let write = || -> std::io::Result<()> {
            let mut at = staging.clone();
            let parts: Vec<_> = e.name.components().collect();
            for part in &parts[..parts.len().saturating_sub(1)] {
                at.push(part);
                if Node::at(&at) != Node::Folder {
                    registry::guarded(|| fs::create_dir(&at))?;
                }
            }
            let path = staging.join(&e.name);
            let mut file = registry::guarded(|| open_new(&path))?;
            file.write_all(&e.bytes)
        };
        write().map_err(|err| unwritten(&dir.join(&e.name), &err))?;
    }
    registry::commit(&staging, dir).map_err(|e| unwritten(dir, &e))?;
    drop(guard);
    Ok(())
}

/// Write every file to a temporary beside it, then rename them all into
/// place. Inside an output folder (`created` given) missing subfolders are
/// made; loose files need their folders to exist.
fn publish_in_place(files: &[(PathBuf, &[u8])], mut created: Option<&mut Created>) -> Result<()> {
    for (path, _) in files {
        destination::check_file(path)?;
        let parent = parent_of(path);
        if created.is_none() && !fs::metadata(&parent).is_ok_and(|m| m.is_dir()) {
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
    if created.is_none() {
        for (path, _) in files {
            names::sweep(&parent_of(path), Some(path));
        }
    }
    let mut temporaries = Temporaries(Vec::new());
    let mut moves = Vec::new();
    for (path, bytes) in files {
        if let Some(c) = created.as_deref_mut() {
            c.ensure(&parent_of(path))?;
        }
        let parent = parent_of(path);
        let (tmp, mut file) =
            create_unique(|| parent.join(names::temporary(path)), Kind::File, open_new)
                .map_err(|e| unwritten(path, &e))?;
        temporaries.0.push((tmp.clone(), Kind::File));
        file.write_all(bytes)
            .and_then(|()| file.sync_all())
            .map_err(|e| unwritten(path, &e))?;
        moves.push((tmp, path));
    }
    // Nothing planted meanwhile where a file goes.
    for (_, path) in &moves {
        destination::check_file(path)?;
    }
    for (tmp, path) in &moves {
        registry::commit(tmp, path).map_err(|e| Error::io(path.display(), &e))?;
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
    fn a_lock_file_of_the_callers_choosing_follows_the_same_rules() {
        let root = scratch("held");
        fs::create_dir_all(&root).unwrap();
        let path = root.join(".batch.lock");
        let held = HeldLock::take(&path, &root).unwrap();
        assert!(!held.was_stale());
        let text = fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with(&format!("{} ", std::process::id())),
            "{text}"
        );
        assert!(HeldLock::take(&path, &root).is_err(), "held by a live run");
        drop(held);
        assert!(!path.exists(), "released on drop");
        fs::write(&path, format!("{} 1", std::process::id())).unwrap();
        assert!(
            HeldLock::take(&path, &root).unwrap().was_stale(),
            "a reused id"
        );
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn a_held_lock_refuses_a_second_writer_and_a_stale_one_is_taken_over() {
        let root = scratch("lock");
        fs::create_dir_all(&root).unwrap();
        let dir = root.join("run");
        let (held, stale) = Lock::take(&dir).unwrap();
        assert!(!stale);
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
