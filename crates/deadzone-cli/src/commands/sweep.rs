//! `deadzone sweep`: a parameter sweep of a scenario.

use std::path::PathBuf;

use anyhow::{Context, Result};
use deadzone::study::{sweep, Metric, StudyKind};

use super::{check_failures, load_applicable, report_study, run_study, summary_files, to_stdout};
use crate::cli::StudyArgs;

pub(crate) fn sweep(file: PathBuf, study: StudyArgs, metric: Metric) -> Result<()> {
    let scenario = load_applicable(&file)?;
    let jobs = sweep::plan(&scenario).with_context(|| format!("sweep of {}", file.display()))?;
    let dir = study.out.join(&scenario.name).join("sweep");
    let (folder, records, complete) = run_study(&dir, StudyKind::Sweep, &scenario, &jobs, &study)?;
    if complete {
        let files = summary_files(&records, || {
            sweep::write(folder.dir(), &scenario, &records, metric)
        })?;
        report_study(folder.dir(), files.len(), &records);
        to_stdout(&deadzone::study::Failures::of(&records).markdown());
        check_failures(&records, study.max_failed_share)?;
    } else {
        check_failures(&records, study.max_failed_share)?;
    }
    Ok(())
}
