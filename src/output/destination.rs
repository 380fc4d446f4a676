//! What is at a destination, looked at without following a link or opening
//! it (a FIFO's open would block), and the rules for replacing it; the
//! folder a destination is in, and a new file created there exclusively.

use std::fs;
use std::path::{Component, Path, PathBuf};

use crate::error::{Error, Result};

/// What a path names, seen without following a final symbolic link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Node {
    Missing,
    File,
    Folder,
    Link,
    /// A device, FIFO or socket, with what it is ("a FIFO").
    Special(&'static str),
}

impl Node {
    pub(super) fn at(path: &Path) -> Node {
        let Ok(meta) = fs::symlink_metadata(clean(path)) else {
            return Node::Missing;
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            Node::Link
        } else if kind.is_dir() {
            Node::Folder
        } else if kind.is_file() {
            Node::File
        } else {
            Node::Special(special(&kind))
        }
    }
}

#[cfg(unix)]
fn special(kind: &fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    if kind.is_char_device() {
        "a character device"
    } else if kind.is_block_device() {
        "a block device"
    } else if kind.is_fifo() {
        "a FIFO (named pipe)"
    } else if kind.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn special(_: &fs::FileType) -> &'static str {
    "a special file"
}

/// `path` without a trailing slash or `.` components, so a check looks at
/// the link itself (`link/` would name its target).
pub(super) fn clean(path: &Path) -> PathBuf {
    let cleaned: PathBuf = path.components().collect();
    if cleaned.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        cleaned
    }
}

fn refuse(path: &Path, why: String) -> Error {
    Error::input(path.display().to_string(), "", why)
}

fn link_message() -> String {
    "is a symbolic link; kinshape does not write through links (nothing was written): remove it or choose another path".into()
}

fn special_message(what: &str, wanted: &str) -> String {
    format!("is {what}, not {wanted}; kinshape replaces only regular files and folders (nothing was written)")
}

/// A file kinshape may create or replace: missing or a regular file.
pub(super) fn check_file(path: &Path) -> Result<()> {
    match Node::at(path) {
        Node::Missing | Node::File => Ok(()),
        Node::Folder => Err(refuse(
            path,
            "is a folder; an output file cannot replace it (nothing was written)".into(),
        )),
        Node::Link => Err(refuse(path, link_message())),
        Node::Special(what) => Err(refuse(path, special_message(what, "a regular file"))),
    }
}

/// An output folder: missing, or a folder (that holds nothing unless `force`).
pub(super) fn check_folder(dir: &Path, force: bool) -> Result<()> {
    match Node::at(dir) {
        Node::Missing => Ok(()),
        Node::Folder if !force && is_busy(dir)? => Err(refuse(
            dir,
            "output folder exists and is not empty; choose another with -o or pass --force to overwrite its files".into(),
        )),
        Node::Folder => Ok(()),
        Node::File => Err(refuse(
            dir,
            "exists and is not a folder; choose a folder with -o".into(),
        )),
        Node::Link => Err(refuse(dir, link_message())),
        Node::Special(what) => Err(refuse(dir, special_message(what, "a folder"))),
    }
}

/// The folders between `dir` and its file `name` (`sub/` of `sub/x.svg`):
/// each missing or a real folder, never a link out of the output folder.
pub(super) fn check_inside(dir: &Path, name: &Path) -> Result<()> {
    let mut at = dir.to_path_buf();
    let parts: Vec<Component> = name.components().collect();
    for part in &parts[..parts.len().saturating_sub(1)] {
        at.push(part);
        match Node::at(&at) {
            Node::Missing => return Ok(()),
            Node::Folder => {}
            Node::Link => return Err(refuse(&at, link_message())),
            Node::File | Node::Special(_) => {
                return Err(refuse(
                    &at,
                    format!(
                        "is not a folder, so {} cannot be written inside it (nothing was written)",
                        name.display()
                    ),
                ))
            }
        }
    }
    Ok(())
}

/// A file's name inside an output folder: relative, without `..`.
pub(super) fn check_name(dir: &Path, name: &Path) -> Result<()> {
    let plain = name.components().all(|c| matches!(c, Component::Normal(_)));
    if plain && name.components().next().is_some() {
        Ok(())
    } else {
        Err(refuse(
            &dir.join(name),
            "is not a file name inside the output folder (nothing was written)".into(),
        ))
    }
}

/// The absolute path a destination resolves to: its folder with every link
/// and `..` resolved when it exists, lexically otherwise. Two outputs with
/// the same key would write one file.
pub(super) fn key(path: &Path) -> PathBuf {
    let absolute = std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let absolute = clean(&absolute);
    match (absolute.parent(), absolute.file_name()) {
        (Some(parent), Some(name)) => fs::canonicalize(parent)
            .map(|p| p.join(name))
            .unwrap_or(absolute.clone()),
        _ => absolute,
    }
}

/// Whether a folder holds files (or anything at all).
pub fn is_busy(dir: &Path) -> Result<bool> {
    Ok(fs::read_dir(dir)
        .map_err(|e| Error::io(dir.display(), &e))?
        .next()
        .is_some())
}

/// The folder `path` is in (`.` for a bare file name).
pub(super) fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Create a new file for writing: fails if anything (a link included) is
/// already at `path`.
pub(super) fn open_new(path: &Path) -> std::io::Result<fs::File> {
    let mut options = fs::OpenOptions::new();
    options.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt as _;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    options.open(path)
}
