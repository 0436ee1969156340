//! The record file of a study folder, `runs/records.jsonl`: one [`RunRecord`] a line, in
//! compact JSON ([`RunRecord::to_json`]), each line carrying the study's [`Identity`].
//!
//! - **Appending**: runs finish in parallel; one [`Appender`] writes each record as one
//!   whole line `json + "\n"` with a single `write` under a mutex, straight to the file (no
//!   buffer of the process), so a killed process loses at most the runs in flight and a
//!   line is torn only by a kill in the middle of that write, or by a full disk (then the
//!   appender cuts the file back to its last whole line).
//! - **Reading** ([`read`]): every line that ends in `\n` must be a record of this study; a
//!   last line without its `\n` is torn, not a record: it is ignored, and
//!   [`truncate`] cuts it away before the next record is appended, so the file stays valid
//!   JSON lines. A malformed whole line is [`StudyError::NotARecordLine`], a line of another
//!   study [`StudyError::Foreign`], both naming the file and the line (from 1).
//! - **Order**: lines are appended in the order the runs finish; a later line of the same
//!   index replaces an earlier one (a fresh run over old records). When a shard's jobs are
//!   all done the file is rewritten atomically ([`rewrite`]) as one line a run by index, so
//!   a finished folder does not depend on threads, kills or resumes.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::output::atomic::AtomicFile;

use super::{Identity, RunRecord, StudyError};

/// The name of the record file, in the folder's `runs/`.
pub const FILE: &str = "records.jsonl";

/// The record file of the study folder `dir`: `dir/runs/records.jsonl`.
pub fn path(dir: &Path) -> PathBuf {
    dir.join("runs").join(FILE)
}

/// A record file as read.
#[derive(Debug, Default)]
pub struct Lines {
    /// The records of the whole lines, in file order.
    pub records: Vec<RunRecord>,
    /// The length in bytes of the whole lines (the file's length unless its last line is
    /// torn).
    pub whole: u64,
    /// Whether the last line is torn (no `\n`): not read, and cut away by [`truncate`].
    pub torn: bool,
}

fn io(path: &Path, source: std::io::Error) -> StudyError {
    StudyError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads the record file `path` of the study folder `dir` (none there: no lines), whose
/// every whole line must be a record of `identity`; `hint` says what to do about a record
/// of another study.
pub fn read(
    path: &Path,
    dir: &Path,
    identity: &Identity,
    hint: &'static str,
) -> Result<Lines, StudyError> {
    let file = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Lines::default()),
        Err(e) => return Err(io(path, e)),
    };
    let mut reader = BufReader::new(file);
    let mut out = Lines::default();
    let mut buf = Vec::new();
    for line in 1.. {
        buf.clear();
        let n = reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| io(path, e))?;
        if n == 0 {
            break;
        }
        if buf.last() != Some(&b'\n') {
            out.torn = true;
            break;
        }
        let (id, r) = std::str::from_utf8(&buf)
            .map_err(serde::de::Error::custom)
            .and_then(RunRecord::from_json)
            .map_err(|source| StudyError::NotARecordLine {
                path: path.to_path_buf(),
                line,
                source,
            })?;
        if id != *identity {
            return Err(StudyError::Foreign {
                dir: dir.to_path_buf(),
                what: format!("the record on line {line} of {}", path.display()),
                found: id.to_string(),
                expected: identity.to_string(),
                hint,
            });
        }
        out.whole += n as u64;
        out.records.push(r);
    }
    Ok(out)
}

/// Cuts the record file `path` to its whole lines, `whole` bytes (see [`Lines`]). Only
/// for the process holding the folder's lock.
pub fn truncate(path: &Path, whole: u64) -> Result<(), StudyError> {
    OpenOptions::new()
        .write(true)
        .open(path)
        .and_then(|f| f.set_len(whole))
        .map_err(|e| io(path, e))
}

/// Writes `records` (by index) as the record file `path`, atomically (a temporary file
/// renamed over it).
pub fn rewrite<'a>(
    path: &Path,
    records: impl IntoIterator<Item = &'a RunRecord>,
    identity: &Identity,
) -> Result<(), StudyError> {
    let mut f = AtomicFile::create(path)?;
    for r in records {
        let w = f.writer();
        w.write_all(r.to_json(identity).as_bytes())
            .and_then(|()| w.write_all(b"\n"))
            .map_err(|e| io(path, e))?;
    }
    f.commit()?;
    Ok(())
}

/// The one writer of a record file: appends whole lines from any thread.
#[derive(Debug)]
pub struct Appender {
    path: PathBuf,
    /// The file, open for appending once the first line comes, and its length.
    file: Mutex<Option<(File, u64)>>,
}

impl Appender {
    /// The appender of the record file `path` (opened, and created, at the first line).
    pub fn new(path: PathBuf) -> Self {
        Self {
            path,
            file: Mutex::new(None),
        }
    }

    /// Appends `r` (of study `identity`) as one line, with one `write` of the whole line.
    /// If the write fails, the file is cut back to the lines before it.
    pub fn append(&self, r: &RunRecord, identity: &Identity) -> Result<(), StudyError> {
        let mut line = r.to_json(identity);
        line.push('\n');
        let mut guard = self.file.lock().unwrap_or_else(|e| e.into_inner());
        if guard.is_none() {
            *guard = Some(self.open().map_err(|e| io(&self.path, e))?);
        }
        let (file, len) = guard.as_mut().expect("opened above");
        match file.write_all(line.as_bytes()) {
            Ok(()) => {
                *len += line.len() as u64;
                Ok(())
            }
            Err(e) => {
                let _ = file.set_len(*len);
                *guard = None;
                Err(io(&self.path, e))
            }
        }
    }

    /// Forgets the open file (after it was replaced by [`rewrite`]): the next line opens
    /// the file under the name again.
    pub fn reset(&self) {
        *self.file.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }

    fn open(&self) -> std::io::Result<(File, u64)> {
        if let Some(dir) = self.path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)?;
        let len = file.metadata()?.len();
        Ok((file, len))
    }
}
