//! `deadzone merge`: the shards of a study joined, with its summary.

use std::path::PathBuf;

use anyhow::{Context, Result};
use deadzone::study::{self, montecarlo, sweep, Metric, StudyKind};

use super::{check_failures, report_study, summary_files};

pub(crate) fn merge(out: PathBuf, shards: Vec<PathBuf>, metric: Metric) -> Result<()> {
    let merged = study::merge(&out, &shards).context("merging shards")?;
    let (scenario, records) = (&merged.scenario, &merged.records);
    let files = summary_files(records, || match merged.folder.kind() {
        StudyKind::MonteCarlo => montecarlo::write(&out, scenario, records).map(|w| w.files),
        StudyKind::Sweep => sweep::write(&out, scenario, records, metric),
    })?;
    report_study(&out, files.len(), records);
    check_failures(records, 1.0)
}
