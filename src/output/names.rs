//! Who owns a temporary, staging folder or lock, and their names.
//!
//! A run is named by its process id and the process's start time (field 22
//! of `/proc/PID/stat`, clock ticks since boot, on Linux): a process id the
//! system has since given to another program has another start time, so a
//! dead run's files are told apart from a live run's.
//!
//! Names (`NAME` is the destination's file name, its first 80 bytes and a
//! hash when longer, so every name fits the file system's limit):
//! - temporary: `.NAME.kinshape-PID-START-RANDOM.tmp`, beside its destination;
//! - staging folder: `.NAME.kinshape-staging-PID-START-RANDOM`, beside the folder;
//! - lock: `.NAME.kinshape-lock`, beside the folder, holding `PID START`.
//!
//! `RANDOM` is 64 bits from a freshly keyed [`RandomState`]: names cannot be
//! guessed in advance, and they are created exclusively anyway.

use std::collections::hash_map::RandomState;
use std::fs;
use std::hash::{BuildHasher, Hash, Hasher};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// A process, by id and start time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Owner {
    pid: u32,
    /// Start time in clock ticks since boot; 0 when unknown.
    start: u64,
}

impl Owner {
    /// This process.
    pub(super) fn me() -> Owner {
        static ME: OnceLock<Owner> = OnceLock::new();
        *ME.get_or_init(|| {
            let pid = std::process::id();
            Owner {
                pid,
                start: start_time(pid).unwrap_or(0),
            }
        })
    }

    /// Parse `PID START` (a lock's content) or a bare `PID`.
    pub(super) fn parse(text: &str) -> Option<Owner> {
        let mut parts = text.split_whitespace();
        let pid: u32 = parts.next()?.parse().ok()?;
        let start: u64 = match parts.next() {
            Some(s) => s.parse().ok()?,
            None => 0,
        };
        if parts.next().is_some() || pid == 0 || pid > i32::MAX as u32 {
            return None;
        }
        Some(Owner { pid, start })
    }

    /// `PID START`.
    pub(super) fn tag(&self) -> String {
        format!("{} {}", self.pid, self.start)
    }

    /// The process id, for messages.
    pub(super) fn pid(&self) -> u32 {
        self.pid
    }

    /// Whether this very process still runs (not merely its id).
    pub(super) fn is_alive(&self) -> bool {
        match (self.start, start_time(self.pid)) {
            (_, None) => pid_exists(self.pid),
            (0, Some(_)) => true,
            (start, Some(now)) => start == now,
        }
    }
}

/// Field 22 of `/proc/PID/stat` (after the parenthesised command name,
/// which may itself hold spaces and parentheses).
fn start_time(pid: u32) -> Option<u64> {
    let text = fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let after = &text[text.rfind(')')? + 1..];
    after.split_whitespace().nth(19)?.parse().ok()
}

/// Whether any process has this id (where /proc cannot say).
fn pid_exists(pid: u32) -> bool {
    if Path::new("/proc/self/stat").exists() {
        return Path::new(&format!("/proc/{pid}")).exists();
    }
    #[cfg(unix)]
    {
        let Ok(id) = libc::pid_t::try_from(pid) else {
            return false;
        };
        // SAFETY: signal 0 only checks that the process exists; `id` > 0
        // (Owner::parse), so no process group is addressed.
        let rc = unsafe { libc::kill(id, 0) };
        rc == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        true
    }
}

/// 64 unpredictable bits.
fn random() -> u64 {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let mut h = RandomState::new().build_hasher();
    COUNTER.fetch_add(1, Ordering::Relaxed).hash(&mut h);
    std::time::SystemTime::now().hash(&mut h);
    std::process::id().hash(&mut h);
    std::thread::current().id().hash(&mut h);
    h.finish()
}

/// A destination's file name, short enough for every name built on it.
pub(super) fn short(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".into());
    if name.len() <= 96 {
        return name;
    }
    let mut cut = 80;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    // FNV-1a: stable across runs, so the lock of a long name is one file.
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3)
    });
    format!("{}-{hash:016x}", &name[..cut])
}

/// A fresh temporary's name for the destination `path`.
pub(super) fn temporary(path: &Path) -> String {
    format!(
        ".{}.kinshape-{}-{:016x}.tmp",
        short(path),
        Owner::me().tag().replace(' ', "-"),
        random()
    )
}

/// A fresh staging folder's name for the folder `dir`.
pub(super) fn staging(dir: &Path) -> String {
    format!(
        ".{}.kinshape-staging-{}-{:016x}",
        short(dir),
        Owner::me().tag().replace(' ', "-"),
        random()
    )
}

/// The lock's name for the folder `dir`.
pub(super) fn lock(dir: &Path) -> String {
    format!(".{}.kinshape-lock", short(dir))
}

/// The owner a temporary's or staging folder's name records.
fn owner_of(name: &str) -> Option<Owner> {
    let at = name.rfind(".kinshape-")?;
    let rest = &name[at + ".kinshape-".len()..];
    let rest = rest
        .strip_prefix("staging-")
        .or_else(|| rest.strip_suffix(".tmp"))?;
    let mut parts = rest.split('-');
    let (pid, start, random) = (parts.next()?, parts.next()?, parts.next()?);
    let hex = random.len() == 16 && random.bytes().all(|b| b.is_ascii_hexdigit());
    if !hex || parts.next().is_some() || !name.starts_with('.') {
        return None;
    }
    Owner::parse(&format!("{pid} {start}"))
}

/// Remove from `folder` the temporaries and staging folders of runs that
/// are gone (only those for the destination `only`, when given). Links are
/// removed themselves, never followed. Costs one listing of the folder.
pub(super) fn sweep(folder: &Path, only: Option<&Path>) {
    let prefix = only.map(|p| format!(".{}.kinshape-", short(p)));
    let Ok(entries) = fs::read_dir(folder) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if prefix
            .as_ref()
            .is_some_and(|p| !name.starts_with(p.as_str()))
        {
            continue;
        }
        if owner_of(&name).is_some_and(|o| !o.is_alive()) {
            let kind = if name.ends_with(".tmp") {
                super::registry::Kind::File
            } else {
                super::registry::Kind::Staging
            };
            super::registry::remove(&entry.path(), kind);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_process_is_alive_and_its_id_with_another_start_time_is_not() {
        let me = Owner::me();
        assert!(me.is_alive());
        if me.start != 0 {
            let reused = Owner {
                pid: me.pid,
                start: me.start + 1,
            };
            assert!(!reused.is_alive());
        }
        assert_eq!(Owner::parse(&me.tag()), Some(me));
        for garbled in ["", "x", "0 5", "4294967295 1", "12 1 2", "-3 4"] {
            assert_eq!(Owner::parse(garbled), None, "{garbled:?}");
        }
    }

    #[test]
    fn names_are_unpredictable_bounded_and_record_their_owner() {
        let long = "é".repeat(200);
        let a = temporary(Path::new(&long));
        let b = temporary(Path::new(&long));
        assert_ne!(a, b);
        assert!(a.len() < 200, "{}", a.len());
        assert_eq!(lock(Path::new(&long)), lock(Path::new(&long)));
        assert_eq!(owner_of(&a), Some(Owner::me()));
        assert_eq!(owner_of(&staging(Path::new("run"))), Some(Owner::me()));
        assert_eq!(owner_of(".x.kinshape-lock"), None);
        assert_eq!(owner_of("x.kinshape-1-2-0123456789abcdef.tmp"), None);
    }
}
