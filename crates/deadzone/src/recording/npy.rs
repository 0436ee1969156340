//! Every control instant streamed to `.npy` files, one per CSV column (see
//! [`crate::output::npy`]): `<dir>/t.npy`, `<dir>/<state>.npy`, …, `<dir>/dhat_minus.npy`.

use std::path::{Path, PathBuf};

use crate::output::npy::NpyColumn;
use crate::output::OutputError;
use crate::signals::Signals;
use crate::sim::Recorder;
use crate::trajectory::Row;

/// The columns of one run being written; a write error stops the writing and is reported by
/// [`take_result`](Self::take_result) once the run has finished (the loop itself never fails on
/// output).
pub struct NpyStreams {
    paths: Vec<PathBuf>,
    columns: Vec<NpyColumn>,
    error: Option<OutputError>,
    committed: Option<Result<Vec<PathBuf>, OutputError>>,
}

impl std::fmt::Debug for NpyStreams {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NpyStreams")
            .field("paths", &self.paths)
            .field("error", &self.error)
            .finish_non_exhaustive()
    }
}

impl NpyStreams {
    /// Opens `<dir>/<column>.npy` for every column of the CSV of `signals` (under temporary
    /// names until the run finishes), first removing the temporary files a killed run left
    /// in `dir` (files as large as what it had streamed; see
    /// [`remove_stale_temps`](crate::output::remove_stale_temps), which leaves a live
    /// writer's alone).
    pub fn create(dir: &Path, signals: &Signals) -> Result<Self, OutputError> {
        crate::output::remove_stale_temps(dir);
        let header = crate::output::csv::header(signals);
        let paths: Vec<PathBuf> = header
            .split(',')
            .map(|c| dir.join(format!("{c}.npy")))
            .collect();
        let columns = paths
            .iter()
            .map(|p| NpyColumn::create(p))
            .collect::<Result<_, _>>()?;
        Ok(Self {
            paths,
            columns,
            error: None,
            committed: None,
        })
    }

    /// The files written, or the first error, once the run has finished (`None` before).
    pub fn take_result(&mut self) -> Option<Result<Vec<PathBuf>, OutputError>> {
        self.committed.take()
    }

    fn push(&mut self, row: &Row<'_>) -> std::io::Result<()> {
        let mut c = self.columns.iter_mut();
        let mut put = |v: f64| match c.next() {
            Some(col) => col.push(v),
            None => Ok(()),
        };
        put(row.t)?;
        for &x in row.x {
            put(x)?;
        }
        for v in [
            row.y,
            row.zm1,
            row.w,
            row.v,
            row.u,
            row.dhat[0],
            row.dhat[1],
        ] {
            put(v)?;
        }
        Ok(())
    }
}

impl Recorder for NpyStreams {
    fn start(&mut self, _: usize, _: usize, _: f64, _: usize) {}

    #[inline]
    fn record(&mut self, _: usize, row: &Row<'_>) {
        if self.error.is_some() {
            return;
        }
        if let Err(source) = self.push(row) {
            self.error = Some(OutputError::Io {
                path: self.paths[0].clone(),
                source,
            });
        }
    }

    /// Commits every file with its length (or drops them all after an error).
    fn finish(&mut self) {
        let columns = std::mem::take(&mut self.columns);
        self.committed = Some(match self.error.take() {
            Some(e) => Err(e),
            None => columns
                .into_iter()
                .zip(&self.paths)
                .map(|(c, p)| c.commit(p))
                .collect(),
        });
    }
}
