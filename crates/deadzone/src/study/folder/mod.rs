//! A study's folder ([`StudyFolder`]): its identity (`identity`), its manifest (`manifest`),
//! its lock (`lock`) and its records; how a study starts there ([`Start`]).
//!
//! ```text
//! <out>/<name>/<kind>/       kind = sweep | montecarlo
//!   .lock                    pid of the process writing here (only while it runs)
//!   manifest.json            {"format": 1, "kind": ..., "study": <identity>}
//!   study.toml               the resolved study definition (the scenario as run)
//!   runs/records.jsonl       one record a line, each with "study": <identity>
//!   summary.csv, ...         the summary, written when the whole study is here
//! ```
//!
//! - **Records**: one file a folder, so one a shard (each shard has its own folder, and the
//!   lock lets one process write there): [`jsonl`] has the format, the torn
//!   last line a kill leaves, and the order. When the jobs of a shard are all done, the file
//!   is rewritten as one line a run by index (unless it already is), so a finished folder is
//!   byte-identical whatever the threads, kills and resumes, and the merge of shards is that
//!   of one machine.
//! - **Identity**: the SHA-256 of the study kind and the resolved `study.toml` (the scenario
//!   with its `[[sweep]]` axes or `[montecarlo]` table, after `--runs`/`--seed`), in hex. It
//!   names what defines the runs, and nothing that does not (`--shard`, threads, `--metric`).
//! - **Lock**: `.lock` is created exclusively (a hard link of a fully written temporary file,
//!   so it never holds a partial pid) and removed when the [`StudyFolder`] is dropped. A lock
//!   whose process is gone (killed) is taken over, and [`StudyFolder::took_over`] says so;
//!   a live one is an error, [`StudyError::Locked`]. Whether a pid is alive is read from
//!   `/proc` (on other systems every pid counts as alive: remove a stale lock by hand).
//! - **Foreign records**: a folder whose manifest or any record names another identity is
//!   refused, with `--resume` as without ([`Start::Fresh`]) — unless the study starts with
//!   [`Start::Overwrite`], which first deletes the folder's records, summary and figures.
//! - **Temporary files** of other processes (killed while writing) are removed on start;
//!   with the lock held no other process can own them.

mod identity;
pub(crate) mod lock;
mod manifest;
mod plan;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use crate::output::{remove_foreign_temps, write_atomic};
use crate::scenario::Scenario;
use crate::study::error::StudyError;
use crate::study::job::{record_shared, tapes_for, Job};
use crate::study::jsonl::{self, Appender};
use crate::study::record::RunRecord;
use crate::study::shard::Shard;

pub use identity::{Identity, StudyKind};
pub use lock::lock_holder;
pub use manifest::{read_manifest, Manifest};

use lock::{Lock, LOCK};
use manifest::write_manifest;

const DEFINITION: &str = "study.toml";

/// The record file of the study folder `dir`, `runs/records.jsonl` (see [`jsonl`]).
pub fn record_path(dir: &Path) -> PathBuf {
    jsonl::path(dir)
}

/// How a study starts in a folder that may hold records already.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// Run every job (of the shard); records of this study already there are replaced
    /// (those of other shards stay), records of another study are an error.
    Fresh,
    /// Keep the records of this study that are there and run the others; records of
    /// another study are an error.
    Resume,
    /// Delete what the folder holds (records, summary, figures), then run every job.
    Overwrite,
}

/// A study folder opened for writing: it holds the lock until dropped.
#[derive(Debug)]
pub struct StudyFolder {
    dir: PathBuf,
    kind: StudyKind,
    identity: Identity,
    /// Whether jobs with a record are skipped ([`Start::Resume`]).
    resume: bool,
    /// The records in the folder by index: those found on opening, then those written.
    records: Mutex<BTreeMap<usize, RunRecord>>,
    /// Whether the record file is not one line a run by index (see [`rewrite`](Self::rewrite)).
    unsorted: AtomicBool,
    appender: Appender,
    lock: Lock,
}

impl StudyFolder {
    /// Opens `dir` for the study of `kind` defined by `scenario`: takes the lock, removes
    /// leftover temporary files, checks (or, with [`Start::Overwrite`], deletes) the records
    /// there, and writes `study.toml` and `manifest.json`.
    pub fn open(
        dir: &Path,
        kind: StudyKind,
        scenario: &Scenario,
        start: Start,
    ) -> Result<Self, StudyError> {
        Self::open_defined(dir, kind, &scenario.to_toml(), start)
    }

    /// [`open`](Self::open) with the resolved `study.toml` text.
    pub(crate) fn open_defined(
        dir: &Path,
        kind: StudyKind,
        toml: &str,
        start: Start,
    ) -> Result<Self, StudyError> {
        std::fs::create_dir_all(dir).map_err(|source| StudyError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let lock = Lock::acquire(dir)?;
        for d in [dir.to_path_buf(), dir.join("runs"), dir.join("worst")] {
            remove_foreign_temps(&d)?;
        }
        let identity = Identity::of(kind, toml);
        if start == Start::Overwrite {
            clear(dir)?;
        }
        let hint = match start {
            Start::Resume => "--resume would take such records for this study's; use another --out",
            _ => "use another --out, or --overwrite to delete them first",
        };
        if let Some(m) = read_manifest(dir)? {
            if m.study != identity.as_str() {
                return Err(StudyError::Foreign {
                    dir: dir.to_path_buf(),
                    what: "the records".into(),
                    found: m.study,
                    expected: identity.to_string(),
                    hint,
                });
            }
        }
        let found = read_on_disk(dir, &identity, hint)?;
        if found.torn {
            jsonl::truncate(&jsonl::path(dir), found.whole)?;
        }
        write_atomic(&dir.join(DEFINITION), toml.as_bytes())?;
        let manifest = Manifest {
            format: 1,
            kind,
            study: identity.to_string(),
        };
        write_manifest(dir, &manifest)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            kind,
            identity,
            resume: start == Start::Resume,
            unsorted: AtomicBool::new(!found.sorted),
            records: Mutex::new(found.records),
            appender: Appender::new(jsonl::path(dir)),
            lock,
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The study kind.
    pub fn kind(&self) -> StudyKind {
        self.kind
    }

    /// The study's identity.
    pub fn identity(&self) -> &Identity {
        &self.identity
    }

    /// The pid of a killed process whose lock this folder took over, if it did.
    pub fn took_over(&self) -> Option<u32> {
        self.lock.took_over
    }

    /// Appends `r` to the record file (from any thread), and returns the file.
    pub fn write_record(&self, r: &RunRecord) -> Result<PathBuf, StudyError> {
        self.appender.append(r, &self.identity)?;
        self.unsorted.store(true, Ordering::Relaxed);
        self.lock_records().insert(r.index, r.clone());
        Ok(record_path(&self.dir))
    }

    /// Replaces every record in the folder by `records` (merge), rewriting the record file.
    pub(crate) fn replace_records(&self, records: &[RunRecord]) -> Result<(), StudyError> {
        *self.lock_records() = records.iter().map(|r| (r.index, r.clone())).collect();
        self.unsorted.store(true, Ordering::Relaxed);
        self.rewrite()
    }

    /// Rewrites the record file as one line a run by index, atomically; nothing to do when
    /// it is that already.
    pub fn rewrite(&self) -> Result<(), StudyError> {
        let records = self.lock_records();
        if !self.unsorted.load(Ordering::Relaxed) {
            return Ok(());
        }
        jsonl::rewrite(&record_path(&self.dir), records.values(), &self.identity)?;
        self.appender.reset();
        self.unsorted.store(false, Ordering::Relaxed);
        Ok(())
    }

    fn lock_records(&self) -> std::sync::MutexGuard<'_, BTreeMap<usize, RunRecord>> {
        self.records.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Runs the jobs of `shard` in parallel (skipping those whose records were found on a
    /// [`Start::Resume`]), appending each record as it completes, and when all are done
    /// [`rewrite`](Self::rewrite)s the record file; returns this shard's records by index.
    pub fn run_jobs(
        &self,
        jobs: &[Job],
        shard: Shard,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<Vec<RunRecord>, StudyError> {
        static NEVER: AtomicBool = AtomicBool::new(false);
        self.run_jobs_cancellable(jobs, shard, progress, &NEVER)
    }

    /// As [`run_jobs`](Self::run_jobs), stopped when `cancel` is set: the jobs under way
    /// stop and write no record, those not started are skipped, and the result is
    /// [`StudyError::Cancelled`]; the records written before stay (resume from them), in
    /// the order they finished.
    pub fn run_jobs_cancellable(
        &self,
        jobs: &[Job],
        shard: Shard,
        progress: &(dyn Fn(u64) + Sync),
        cancel: &AtomicBool,
    ) -> Result<Vec<RunRecord>, StudyError> {
        let mine: Vec<&Job> = jobs.iter().filter(|j| shard.owns(j.index)).collect();
        // Planned from the jobs that will run: a resumed job's record is read, not run.
        let tapes = {
            let done = self.lock_records();
            tapes_for(
                mine.iter()
                    .copied()
                    .filter(|j| !(self.resume && done.contains_key(&j.index))),
            )
        };
        let records: Result<Vec<RunRecord>, StudyError> = crate::parallel::try_map(&mine, |job| {
            let found = self
                .resume
                .then(|| self.lock_records().get(&job.index).cloned())
                .flatten();
            if let Some(r) = found {
                if let Ok(s) = &job.spec {
                    progress(s.experiment.steps as u64 + 1);
                }
                return Ok(r);
            }
            let r = record_shared(job, progress, cancel, &tapes)?;
            self.write_record(&r)?;
            Ok(r)
        });
        let mut records = records?;
        records.sort_by_key(|r| r.index);
        self.rewrite()?;
        Ok(records)
    }
}

/// Deletes what a study writes into `dir` (not the lock): `runs/`, `worst/` and the files
/// directly in `dir`.
fn clear(dir: &Path) -> Result<(), StudyError> {
    let io = |path: &Path, source| StudyError::Io {
        path: path.to_path_buf(),
        source,
    };
    for sub in ["runs", "worst"] {
        let p = dir.join(sub);
        match std::fs::remove_dir_all(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&p, e)),
            _ => {}
        }
    }
    for e in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
        let e = e.map_err(|e| io(dir, e))?;
        if e.file_name() != LOCK && e.file_type().map_err(|x| io(&e.path(), x))?.is_file() {
            std::fs::remove_file(e.path()).map_err(|x| io(&e.path(), x))?;
        }
    }
    Ok(())
}

/// Reads every record of `dir` (sorted by index; of a record file's torn last line, none),
/// all of which must belong to the study `identity`. A line that does not parse is an error
/// that names it.
pub fn read_records(dir: &Path, identity: &Identity) -> Result<Vec<RunRecord>, StudyError> {
    let found = read_on_disk(dir, identity, "merge joins the shards of one study")?;
    Ok(found.records.into_values().collect())
}

/// The records of a folder as read.
struct OnDisk {
    /// By index: the lines of the record file in their order (a later line of an index
    /// replaces an earlier one).
    records: BTreeMap<usize, RunRecord>,
    /// Whether the record file is one line a run by index.
    sorted: bool,
    /// Whether the record file's last line is torn, and the length of its whole lines.
    torn: bool,
    whole: u64,
}

fn read_on_disk(dir: &Path, identity: &Identity, hint: &'static str) -> Result<OnDisk, StudyError> {
    let lines = jsonl::read(&record_path(dir), dir, identity, hint)?;
    let sorted = !lines.torn && lines.records.windows(2).all(|w| w[0].index < w[1].index);
    let records = lines.records.into_iter().map(|r| (r.index, r)).collect();
    Ok(OnDisk {
        records,
        sorted,
        torn: lines.torn,
        whole: lines.whole,
    })
}
