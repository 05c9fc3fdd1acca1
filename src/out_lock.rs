//! A lock on an output directory, so that two processes never write into one directory at once
//! (render.exr of one and checkpoint.bin of the other). The lock is the file DIR/.ppmlab.lock,
//! created with O_EXCL (`create_new`) and holding its owner (pid, host, process start time,
//! command line) as JSON; it is removed when the lock is dropped. A lock whose owner is gone
//! (same host, the pid no longer runs or runs another process) is stale and taken over with a
//! warning; a lock of another host cannot be checked and is respected.

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The lock file's name inside an output directory.
pub const LOCK_NAME: &str = ".ppmlab.lock";

/// Who holds a lock.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    /// Process id.
    pub pid: u32,
    /// Host name.
    pub host: String,
    /// The process's start time (clock ticks since boot, /proc/PID/stat field 22), where
    /// known: tells a live holder from a later process that reuses its pid.
    pub start: Option<u64>,
    /// The holder's command line.
    pub command: String,
    /// When the lock was taken (seconds since the Unix epoch).
    pub since_unix_s: u64,
}

impl Holder {
    /// This process.
    pub fn this_process() -> Holder {
        let pid = std::process::id();
        let mut command = std::env::args().collect::<Vec<_>>().join(" ");
        if command.chars().count() > 200 {
            command = command.chars().take(200).collect::<String>() + "…";
        }
        Holder {
            pid,
            host: host_name(),
            start: start_ticks(pid),
            command,
            since_unix_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        }
    }

    /// True when the holder is known to be gone: on this host, its pid runs no process, or a
    /// process started at another time (the pid was reused).
    pub fn is_gone(&self) -> bool {
        if self.host != host_name() {
            return false;
        }
        if !pid_alive(self.pid) {
            return true;
        }
        matches!((self.start, start_ticks(self.pid)), (Some(a), Some(b)) if a != b)
    }

    /// "pid P on HOST (`COMMAND`, since S s after the Unix epoch)".
    pub fn describe(&self) -> String {
        format!(
            "pid {} on {} (`{}`, since {} s after the Unix epoch)",
            self.pid, self.host, self.command, self.since_unix_s
        )
    }
}

/// A held lock on an output directory; dropping it removes the lock file.
#[derive(Debug)]
pub struct OutDirLock {
    path: PathBuf,
    holder: Holder,
    /// A warning to show, when a stale lock was taken over.
    pub warning: Option<String>,
}

impl OutDirLock {
    /// Locks `dir` (which must exist) or fails at once naming the holder; `flag` names the
    /// option that chose the directory in messages (e.g. "--out").
    pub fn acquire(dir: &Path, flag: &str) -> anyhow::Result<OutDirLock> {
        let path = dir.join(LOCK_NAME);
        let me = Holder::this_process();
        let mut warning = None;
        for _ in 0..3 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let json = serde_json::to_vec(&me)?;
                    f.write_all(&json)
                        .and_then(|_| f.sync_all())
                        .with_context(|| format!("{}: cannot write the lock", path.display()))?;
                    return Ok(OutDirLock {
                        path,
                        holder: me,
                        warning,
                    });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let text = std::fs::read_to_string(&path).unwrap_or_default();
                    let Ok(h) = serde_json::from_str::<Holder>(&text) else {
                        bail!(
                            "{flag} {}: the directory is locked by {}, whose holder cannot be \
                             read (being written, or damaged); if no ppmlab writes into this \
                             directory, remove {}",
                            dir.display(),
                            path.display(),
                            path.display()
                        );
                    };
                    if !h.is_gone() {
                        bail!(
                            "{flag} {}: another ppmlab writes into this directory: {}; wait for \
                             it to end or choose another {flag} (if that process is not \
                             ppmlab's, remove {})",
                            dir.display(),
                            h.describe(),
                            path.display()
                        );
                    }
                    take_over_stale(&path, &h)?;
                    warning = Some(format!(
                        "{flag} {}: took over a stale lock of {} (that process is gone)",
                        dir.display(),
                        h.describe()
                    ));
                }
                Err(e) => {
                    return Err(e).with_context(|| {
                        format!("{flag} {}: cannot create the lock file", dir.display())
                    })
                }
            }
        }
        bail!(
            "{flag} {}: could not take the lock {} (other processes keep taking it)",
            dir.display(),
            path.display()
        )
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Who writes into `dir` now: the holder of its lock unless that process is gone (None
    /// also when there is no lock, or it cannot be read).
    pub fn live_holder(dir: &Path) -> Option<Holder> {
        let text = std::fs::read_to_string(dir.join(LOCK_NAME)).ok()?;
        let h: Holder = serde_json::from_str(&text).ok()?;
        (!h.is_gone()).then_some(h)
    }
}

impl Drop for OutDirLock {
    fn drop(&mut self) {
        // Remove the file only while it is still ours.
        let ours = std::fs::read_to_string(&self.path)
            .ok()
            .and_then(|t| serde_json::from_str::<Holder>(&t).ok())
            .is_some_and(|h| h == self.holder);
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Removes a stale lock without removing a fresh one another process may have put in its
/// place meanwhile: the file is renamed aside (atomic), checked, and put back if it is not the
/// stale holder's.
fn take_over_stale(path: &Path, stale: &Holder) -> anyhow::Result<()> {
    let aside = path.with_extension(format!("stale-{}", std::process::id()));
    if std::fs::rename(path, &aside).is_err() {
        return Ok(()); // Someone else removed it: try again.
    }
    let moved = std::fs::read_to_string(&aside)
        .ok()
        .and_then(|t| serde_json::from_str::<Holder>(&t).ok());
    if moved.as_ref() != Some(stale) {
        // A fresh lock: put it back unless yet another one took its place.
        let _ = std::fs::hard_link(&aside, path);
    }
    let _ = std::fs::remove_file(&aside);
    Ok(())
}

/// True when a process with this pid exists (kill(pid, 0) succeeds or is refused for
/// permission).
fn pid_alive(pid: u32) -> bool {
    let Ok(p) = i32::try_from(pid) else {
        return false;
    };
    if p <= 0 {
        return false;
    }
    // SAFETY: signal 0 only checks that the process exists; no signal is sent.
    let r = unsafe { libc::kill(p, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// The start time of a process (field 22 of /proc/PID/stat), where /proc has it.
fn start_ticks(pid: u32) -> Option<u64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after its end.
    let rest = &stat[stat.rfind(')')? + 1..];
    rest.split_whitespace().nth(19)?.parse().ok()
}

/// This host's name.
fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname NUL-terminates within it or
    // truncates (the last byte stays 0).
    let r = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) };
    if r != 0 {
        return "unknown-host".into();
    }
    let n = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
    String::from_utf8_lossy(&buf[..n]).into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ppmlab-lock-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_second_lock_fails_naming_the_holder_and_drop_releases() {
        let d = dir("second");
        let a = OutDirLock::acquire(&d, "--out").unwrap();
        assert!(a.warning.is_none());
        let e = OutDirLock::acquire(&d, "--out").unwrap_err().to_string();
        assert!(
            e.contains(&format!("pid {}", std::process::id())) && e.contains("--out"),
            "{e}"
        );
        drop(a);
        assert!(!d.join(LOCK_NAME).exists(), "dropping removes the lock");
        let b = OutDirLock::acquire(&d, "--out").unwrap();
        drop(b);
    }

    #[test]
    fn stale_locks_are_taken_over_and_foreign_ones_respected() {
        let d = dir("stale");
        let mut h = Holder::this_process();
        // A pid that runs no process (above the kernel's pid_max of 2^22).
        h.pid = 4_194_304 + 17;
        std::fs::write(d.join(LOCK_NAME), serde_json::to_vec(&h).unwrap()).unwrap();
        let l = OutDirLock::acquire(&d, "--out").unwrap();
        assert!(
            l.warning.as_deref().unwrap().contains("stale"),
            "{:?}",
            l.warning
        );
        drop(l);
        // This process, but started at another time: a reused pid.
        let mut h = Holder::this_process();
        h.start = h.start.map(|s| s + 1);
        if h.start.is_some() {
            std::fs::write(d.join(LOCK_NAME), serde_json::to_vec(&h).unwrap()).unwrap();
            assert!(OutDirLock::acquire(&d, "--out").unwrap().warning.is_some());
        }
        // Another host's lock cannot be checked: it holds.
        let mut h = Holder::this_process();
        h.pid = 4_194_304 + 17;
        h.host = "elsewhere.example".into();
        std::fs::write(d.join(LOCK_NAME), serde_json::to_vec(&h).unwrap()).unwrap();
        let e = OutDirLock::acquire(&d, "--out").unwrap_err().to_string();
        assert!(e.contains("elsewhere.example"), "{e}");
        // An unreadable lock holds too, and says how to clear it.
        std::fs::write(d.join(LOCK_NAME), b"{garbage").unwrap();
        let e = OutDirLock::acquire(&d, "--out").unwrap_err().to_string();
        assert!(e.contains("cannot be read") && e.contains("remove"), "{e}");
    }
}
