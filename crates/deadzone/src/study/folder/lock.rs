//! `.lock`, the file that lets one process write to a study folder: [`Lock`], held until
//! dropped, and [`lock_holder`], the live process that holds a folder's lock.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::output::atomic::temp_path;
use crate::study::error::StudyError;

/// The name of the lock file, in the study folder.
pub(super) const LOCK: &str = ".lock";

/// Whether process `pid` is alive (not a zombie). Read from `/proc` on Linux; elsewhere
/// every pid counts as alive.
fn alive(pid: u32) -> bool {
    if !cfg!(target_os = "linux") {
        return true;
    }
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the parenthesized command name: `pid (comm) S ...`.
        Ok(stat) => stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().next())
            .is_none_or(|state| state != "Z" && state != "X"),
        Err(_) => false,
    }
}

/// The pid in a lock file's text, if it holds one.
fn lock_pid(text: &str) -> Option<u32> {
    text.trim().parse().ok()
}

/// The live process holding the lock of `dir`, if any.
pub fn lock_holder(dir: &Path) -> Option<u32> {
    std::fs::read_to_string(dir.join(LOCK))
        .ok()
        .and_then(|t| lock_pid(&t))
        .filter(|&pid| alive(pid))
}

/// `dir/.lock` (or another lock file of `dir`), held by this process until dropped.
#[derive(Debug)]
pub(crate) struct Lock {
    path: PathBuf,
    content: String,
    /// The pid of a killed process whose lock this one took over, if it did.
    pub(super) took_over: Option<u32>,
}

impl Lock {
    /// Takes the lock of `dir`: a live holder is an error, a stale lock is taken over.
    pub(super) fn acquire(dir: &Path) -> Result<Self, StudyError> {
        Self::acquire_file(dir, LOCK)
    }

    /// Takes the lock file `dir/name`, as [`acquire`](Self::acquire) takes `dir/.lock`.
    pub(crate) fn acquire_file(dir: &Path, name: &str) -> Result<Self, StudyError> {
        let path = dir.join(name);
        let io = |p: &Path, source| StudyError::Io {
            path: p.to_path_buf(),
            source,
        };
        let content = format!("{}\n", std::process::id());
        let mut took_over = None;
        let mut unreadable = 0;
        loop {
            match create_with(&path, &content) {
                Ok(()) => {
                    return Ok(Self {
                        path,
                        content,
                        took_over,
                    })
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
                Err(e) => return Err(io(&path, e)),
            }
            let text = match std::fs::read_to_string(&path) {
                Ok(t) => t,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(io(&path, e)),
            };
            let Some(pid) = lock_pid(&text) else {
                // A lock file created before its pid is written (as `create_with` does where
                // hard links are not supported): give it a moment.
                unreadable += 1;
                if unreadable > 20 {
                    return Err(StudyError::BadLock {
                        path,
                        dir: dir.to_path_buf(),
                        content: text,
                    });
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
                continue;
            };
            if alive(pid) {
                return Err(StudyError::Locked {
                    dir: dir.to_path_buf(),
                    pid,
                });
            }
            // A stale lock: move it aside (atomically, so only one process takes it), and
            // check that what was moved is the stale lock, not a fresh one of a process
            // that took it over in between (then put that back).
            let aside = temp_path(&path);
            match std::fs::rename(&path, &aside) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(e) => return Err(io(&path, e)),
            }
            let moved = std::fs::read_to_string(&aside).unwrap_or_default();
            if lock_pid(&moved) == Some(pid) {
                took_over = Some(pid);
            } else {
                let _ = std::fs::hard_link(&aside, &path);
            }
            let _ = std::fs::remove_file(&aside);
        }
    }
}

/// Creates `path` holding `content`, failing with `AlreadyExists` if it exists. The file
/// appears complete: it is a hard link of a written temporary file (or, where hard links
/// are not supported, created with `create_new` and then written).
fn create_with(path: &Path, content: &str) -> std::io::Result<()> {
    let tmp = temp_path(path);
    std::fs::write(&tmp, content)?;
    let linked = std::fs::hard_link(&tmp, path);
    let _ = std::fs::remove_file(&tmp);
    match linked {
        Err(e) if e.kind() != std::io::ErrorKind::AlreadyExists => {
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)?;
            f.write_all(content.as_bytes())
        }
        other => other,
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Only our own lock (a lock taken over while we looked away is not ours to remove).
        if std::fs::read_to_string(&self.path).is_ok_and(|t| t == self.content) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dz-folder-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_live_lock_refuses_a_stale_one_is_taken_over() {
        let dir = tmp("lock");
        let held = Lock::acquire(&dir).unwrap();
        assert_eq!(held.took_over, None);
        let e = Lock::acquire(&dir).unwrap_err().to_string();
        let want = format!(
            "another deadzone process (pid {}) is writing to {}",
            std::process::id(),
            dir.display()
        );
        assert!(e.starts_with(&want), "{e}");
        drop(held);
        assert!(!dir.join(LOCK).exists(), "not released");
        // A lock of a process that is gone (pid beyond the kernel's maximum).
        std::fs::write(dir.join(LOCK), "4194305\n").unwrap();
        let l = Lock::acquire(&dir).unwrap();
        assert_eq!(l.took_over, Some(4_194_305));
        drop(l);
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(names.is_empty(), "{names:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
