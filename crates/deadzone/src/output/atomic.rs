//! Atomic file output: write to a temporary file beside the target, then rename, so an
//! interrupted run never leaves a half-written file under the final name.
//!
//! Temporary names are `<name>.tmp-<pid>-<n>`: `pid` is the writing process, `n` a counter
//! of the process. The writer holds an exclusive advisory lock on its temporary file
//! ([`File::try_lock`]) until it is renamed. The temporary file is removed on every error
//! path (creation, write, flush, sync, rename) and when an [`AtomicFile`] is dropped
//! uncommitted; only a killed process leaves one behind. [`remove_foreign_temps`] cleans
//! those up in a folder the caller holds the lock of (the studies, on start), and
//! [`remove_stale_temps`] in any folder (`run`, `paper`): it removes only files that no
//! process holds locked and that nobody has written for [`STALE_AFTER`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use super::OutputError;

static COUNTER: AtomicUsize = AtomicUsize::new(0);

/// A buffered file that appears under its final name only on [`commit`](Self::commit).
/// Dropped without commit, or when committing fails, it removes its temporary file.
pub struct AtomicFile {
    target: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
    /// Whether the temporary file still exists and must be removed on drop.
    armed: bool,
}

/// The temporary path beside `path` for this process: `<name>.tmp-<pid>-<n>`.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(format!(
        ".tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    path.with_file_name(name)
}

/// The process id in a temporary file name made by [`temp_path`] (`….tmp-<pid>-<n>`), or
/// `None` for any other name.
pub fn temp_owner(file_name: &str) -> Option<u32> {
    let at = file_name.rfind(".tmp-")?;
    let (pid, n) = file_name[at + ".tmp-".len()..].split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if digits(pid) && digits(n) {
        pid.parse().ok()
    } else {
        None
    }
}

/// Removes the temporary files of other processes directly in `dir` (not in sub-folders),
/// and returns how many it removed. A missing `dir` has none.
///
/// Only call it while no other process may write into `dir` (the studies hold the folder's
/// lock): a temporary file of another process is then the leftover of a killed one.
pub fn remove_foreign_temps(dir: &Path) -> Result<usize, OutputError> {
    let io = |source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    };
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(0),
        Err(e) => return Err(io(e)),
    };
    let own = std::process::id();
    let mut removed = 0;
    for entry in entries {
        let entry = entry.map_err(io)?;
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temp_owner) else {
            continue;
        };
        if pid != own && entry.file_type().map_err(io)?.is_file() {
            match std::fs::remove_file(entry.path()) {
                Ok(()) => removed += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(source) => {
                    return Err(OutputError::Io {
                        path: entry.path(),
                        source,
                    })
                }
            }
        }
    }
    Ok(removed)
}

/// How long a temporary file must have gone unwritten before [`remove_stale_temps`] may
/// remove it: much longer than a writer takes between creating and locking its file.
pub const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(2);

/// Removes, best effort, the temporary files directly in `dir` (not in sub-folders) that a
/// killed process left, and returns how many it removed: for folders written without a
/// lock (`run`, `paper`, a run's `.npy` folder), where another live process may be writing.
///
/// A file is removed only when its name is exactly `<name>.tmp-<pid>-<n>`, it was last
/// written more than [`STALE_AFTER`] ago, and its lock can be taken: a live writer (of any
/// process, on any machine sharing the folder, whatever its process id) holds it. Where the file
/// system does not support locks nothing is removed, and a file that cannot be read or
/// removed is left.
pub fn remove_stale_temps(dir: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if name.to_str().and_then(temp_owner).is_some() && is_stale(&path) {
            // Removed while this process holds the lock; the lock goes with the file.
            if let Ok(file) = File::open(&path) {
                if file.try_lock().is_ok() && std::fs::remove_file(&path).is_ok() {
                    removed += 1;
                }
            }
        }
    }
    removed
}

/// Whether the regular file `path` was last written more than [`STALE_AFTER`] ago.
fn is_stale(path: &Path) -> bool {
    std::fs::symlink_metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .and_then(|m| m.modified().ok())
        .and_then(|t| t.elapsed().ok())
        .is_some_and(|age| age > STALE_AFTER)
}

impl AtomicFile {
    /// Opens `<name>.tmp-<pid>-<n>` beside `path` for writing (creating parent folders).
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let io = |source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        };
        if let Some(dir) = path.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir).map_err(io)?;
            }
        }
        let tmp = temp_path(path);
        let file = File::create(&tmp).map_err(io)?;
        // Held until the file is renamed, so that `remove_stale_temps` of another process
        // leaves it alone. Where the file system has no locks, cleaning removes nothing.
        let _ = file.try_lock();
        Ok(Self {
            target: path.to_path_buf(),
            tmp,
            writer: Some(BufWriter::with_capacity(1 << 20, file)),
            armed: true,
        })
    }

    /// The buffered writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("not committed")
    }

    fn io(&self, source: std::io::Error) -> OutputError {
        OutputError::Io {
            path: self.target.clone(),
            source,
        }
    }

    /// Flushes, syncs and renames the file to its final name. On any error the temporary
    /// file is removed.
    pub fn commit(mut self) -> Result<PathBuf, OutputError> {
        let w = self.writer.take().expect("not committed");
        let file = w.into_inner().map_err(|e| self.io(e.into_error()))?;
        file.sync_all().map_err(|e| self.io(e))?;
        // On Unix the file stays open, and locked, until it has its final name (the end of
        // this function); elsewhere an open file may not be renamable, so it is closed first.
        #[cfg(unix)]
        let _open_until_renamed = file;
        #[cfg(not(unix))]
        #[allow(clippy::drop_non_drop)] // `File` has no `Drop` on wasm32
        drop(file);
        self.rename()
    }

    fn rename(&mut self) -> Result<PathBuf, OutputError> {
        std::fs::rename(&self.tmp, &self.target).map_err(|e| self.io(e))?;
        self.armed = false;
        Ok(self.target.clone())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        self.writer.take();
        if self.armed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<PathBuf, OutputError> {
    let mut f = AtomicFile::create(path)?;
    f.writer()
        .write_all(bytes)
        .map_err(|source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("dz-atomic-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn appears_only_on_commit() {
        let dir = tmp_dir("commit");
        let path = dir.join("a.txt");
        {
            let mut f = AtomicFile::create(&path).unwrap();
            f.writer().write_all(b"half").unwrap();
            // dropped without commit
        }
        assert!(!path.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        write_atomic(&path, b"whole").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"whole");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A rename that fails (the target is a non-empty folder) leaves no temporary file.
    #[test]
    fn a_failed_commit_removes_its_temporary_file() {
        let dir = tmp_dir("fail");
        let path = dir.join("a.json");
        std::fs::create_dir_all(path.join("occupied")).unwrap();
        let e = write_atomic(&path, b"whole").unwrap_err();
        assert!(e.to_string().contains("a.json"), "{e}");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["a.json"], "left over");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temporary_names_and_their_owners() {
        let p = temp_path(Path::new("d/flex.png"));
        let name = p.file_name().unwrap().to_str().unwrap();
        assert!(name.starts_with("flex.png.tmp-"), "{name}");
        assert_eq!(temp_owner(name), Some(std::process::id()));
        let p = temp_path(Path::new("000001.json"));
        assert_eq!(
            temp_owner(p.to_str().unwrap()),
            Some(std::process::id()),
            "{p:?}"
        );
        assert_eq!(temp_owner("a.svg.tmp-42-7"), Some(42));
        for other in [
            "000001.json",
            "000001.json.tmp-42",
            "flex.tmp-42-3.png",
            "a.tmp-x",
            "a.tmp-",
            "a.tmp-1-",
            "a.tmp-1.",
            "tmp-1",
        ] {
            assert_eq!(temp_owner(other), None, "{other}");
        }
    }

    /// A file being written holds its lock: however old it looks, it is not stale, and it
    /// still commits.
    #[test]
    fn a_file_being_written_is_never_stale() {
        let dir = tmp_dir("live");
        let mut f = AtomicFile::create(&dir.join("a.csv")).unwrap();
        f.writer().write_all(b"x").unwrap();
        let tmp = std::fs::read_dir(&dir)
            .unwrap()
            .next()
            .unwrap()
            .unwrap()
            .path();
        File::options()
            .write(true)
            .open(&tmp)
            .unwrap()
            .set_modified(std::time::SystemTime::now() - std::time::Duration::from_secs(3600))
            .unwrap();
        assert_eq!(remove_stale_temps(&dir), 0);
        assert!(tmp.exists());
        f.commit().unwrap();
        assert!(dir.join("a.csv").exists());
        assert_eq!(remove_stale_temps(&dir.join("none")), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn foreign_temporary_files_are_removed() {
        let dir = tmp_dir("foreign");
        std::fs::create_dir_all(&dir).unwrap();
        for n in ["r.json.tmp-999999-0", "h.png.tmp-1-3", "keep.json"] {
            std::fs::write(dir.join(n), b"x").unwrap();
        }
        let own = temp_path(&dir.join("mine.json"));
        std::fs::write(&own, b"x").unwrap();
        assert_eq!(remove_foreign_temps(&dir).unwrap(), 2);
        assert!(dir.join("keep.json").exists() && own.exists());
        assert_eq!(remove_foreign_temps(&dir.join("none")).unwrap(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
