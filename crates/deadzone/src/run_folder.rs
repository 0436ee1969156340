//! The folder of a scenario's runs, `<out>/<name>/`, written as one set: it holds the
//! previous set of runs, the new one, or (for the instant between two renames, or after a
//! kill in it) nothing; never files of two sets.
//!
//! ```text
//! <out>/.<name>.lock                 pid of the process writing <name> (while it writes)
//! <out>/.<name>.tmp-<pid>-<n>/<name>/ the new set, written here first
//! <out>/<name>/                      the last set committed
//! ```
//!
//! - [`RunFolder::open`] takes the lock (a second writer of the same name is refused,
//!   [`StudyError::Locked`]), removes the staging folders killed writers left, and creates
//!   its own: an `<out>` that cannot be written is found there, before any run is computed;
//! - the runs and their files are written into [`RunFolder::root`] (`.npy` streams as well);
//! - [`RunFolder::commit`] moves the previous set aside, the new one into place, and removes
//!   the previous one. Dropped without a commit (an error, a panic), the staging folder is
//!   removed and `<out>/<name>` is as it was.

use std::path::{Path, PathBuf};

use crate::output::atomic::temp_path;
use crate::study::folder::lock::Lock;
use crate::study::StudyError;

/// A set of runs being written (see the module).
#[derive(Debug)]
pub struct RunFolder {
    /// `<out>/<name>`.
    target: PathBuf,
    /// `<out>/.<name>.tmp-<pid>-<n>`, the root the runs are written under.
    staging: PathBuf,
    committed: bool,
    _lock: Lock,
}

impl RunFolder {
    /// Opens `<out>/<name>` for a new set of runs (see the module).
    pub fn open(out: &Path, name: &str) -> Result<Self, StudyError> {
        std::fs::create_dir_all(out).map_err(io(out))?;
        let lock = Lock::acquire_file(out, &format!(".{name}.lock"))?;
        // With the lock held, a staging folder of this name is a killed writer's.
        let prefix = format!(".{name}.tmp-");
        for entry in std::fs::read_dir(out).map_err(io(out))?.flatten() {
            let stale = entry
                .file_name()
                .to_str()
                .is_some_and(|n| n.starts_with(&prefix));
            if stale && entry.file_type().is_ok_and(|t| t.is_dir()) {
                std::fs::remove_dir_all(entry.path()).map_err(io(&entry.path()))?;
            }
        }
        let staging = temp_path(&out.join(format!(".{name}")));
        let root = staging.join(name);
        std::fs::create_dir_all(&root).map_err(io(&root))?;
        Ok(Self {
            target: out.join(name),
            staging,
            committed: false,
            _lock: lock,
        })
    }

    /// The folder to write the runs under, in place of `<out>`: they go to
    /// `root/<name>/`, as they would go to `<out>/<name>/`.
    pub fn root(&self) -> &Path {
        &self.staging
    }

    /// Puts the new set in place of the previous one and returns its folder, `<out>/<name>`.
    pub fn commit(mut self) -> Result<PathBuf, StudyError> {
        let name = self.target.file_name().expect("a folder name").to_owned();
        let aside = self
            .staging
            .join(format!("{}.previous", name.to_string_lossy()));
        match std::fs::rename(&self.target, &aside) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(&self.target)(e)),
        }
        std::fs::rename(self.staging.join(&name), &self.target).map_err(io(&self.target))?;
        self.committed = true;
        let _ = std::fs::remove_dir_all(&self.staging);
        Ok(self.target.clone())
    }
}

/// The error of an I/O operation on `path`.
fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StudyError {
    let path = path.to_path_buf();
    move |source| StudyError::Io { path, source }
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("dz-runfolder-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// A committed set replaces the previous one whole; an uncommitted one leaves it as it
    /// was; a second writer of the name is refused while the first holds it.
    #[test]
    fn a_set_replaces_the_previous_one_whole_or_not_at_all() {
        let out = tmp("set");
        let f = RunFolder::open(&out, "s").unwrap();
        std::fs::write(f.root().join("s").join("a.csv"), "old").unwrap();
        std::fs::write(f.root().join("s").join("old-only.csv"), "old").unwrap();
        assert!(matches!(
            RunFolder::open(&out, "s"),
            Err(StudyError::Locked { .. })
        ));
        // Another name in the same folder is another writer's.
        drop(RunFolder::open(&out, "other").unwrap());
        f.commit().unwrap();
        assert_eq!(names(&out.join("s")), ["a.csv", "old-only.csv"]);
        // Written and dropped without a commit: the previous set stays.
        let g = RunFolder::open(&out, "s").unwrap();
        std::fs::write(g.root().join("s").join("a.csv"), "new").unwrap();
        drop(g);
        assert_eq!(std::fs::read_to_string(out.join("s/a.csv")).unwrap(), "old");
        // Committed: the new set only, nothing left beside it.
        let h = RunFolder::open(&out, "s").unwrap();
        std::fs::write(h.root().join("s").join("a.csv"), "new").unwrap();
        h.commit().unwrap();
        assert_eq!(names(&out.join("s")), ["a.csv"]);
        assert_eq!(std::fs::read_to_string(out.join("s/a.csv")).unwrap(), "new");
        assert_eq!(names(&out), ["s"]);
        std::fs::remove_dir_all(&out).unwrap();
    }

    /// A killed writer's staging folder is removed by the next writer of the name.
    #[test]
    fn a_killed_writers_staging_folder_is_removed() {
        let out = tmp("killed");
        std::fs::create_dir_all(out.join(".s.tmp-999999-0/s")).unwrap();
        std::fs::create_dir_all(out.join(".t.tmp-999999-0/t")).unwrap();
        let f = RunFolder::open(&out, "s").unwrap();
        assert!(!out.join(".s.tmp-999999-0").exists());
        assert!(out.join(".t.tmp-999999-0").exists(), "another name's");
        drop(f);
        std::fs::remove_dir_all(&out).unwrap();
    }

    /// An output folder that cannot be created is found when the folder is opened.
    #[test]
    fn an_unwritable_out_is_found_at_once() {
        let out = tmp("blocked");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("file"), "").unwrap();
        let e = RunFolder::open(&out.join("file").join("sub"), "s").unwrap_err();
        assert!(matches!(e, StudyError::Io { .. }), "{e}");
        std::fs::remove_dir_all(&out).unwrap();
    }
}
