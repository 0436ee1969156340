//! `deadzone montecarlo`: a Monte Carlo study of a scenario.

use std::path::PathBuf;

use anyhow::{Context, Result};
use deadzone::study::{montecarlo, StudyKind};

use super::{check_failures, load_applicable, report_study, run_study, summary_files, to_stdout};
use crate::cli::StudyArgs;

pub(crate) fn montecarlo(
    file: PathBuf,
    study: StudyArgs,
    runs: Option<usize>,
    seed: Option<u64>,
) -> Result<()> {
    let mut scenario = load_applicable(&file)?;
    let Some(mc) = scenario.montecarlo.as_mut() else {
        return Err(deadzone::scenario::ScenarioError::Invalid {
            field: "montecarlo".into(),
            reason: "missing: deadzone montecarlo needs a [montecarlo] table".into(),
        })
        .with_context(|| format!("scenario file {}", file.display()));
    };
    if let Some(r) = runs {
        mc.runs = r;
    }
    if let Some(s) = seed {
        mc.seed = s;
    }
    // Only this shard's draws are set up: a shard of a 100 000-run study plans ~1/N of them.
    let shard = study.shard.unwrap_or(deadzone::study::Shard::ALL);
    let jobs = montecarlo::plan_shard(&scenario, shard)
        .with_context(|| format!("Monte Carlo study of {}", file.display()))?;
    let dir = study.out.join(&scenario.name).join("montecarlo");
    let (folder, records, complete) =
        run_study(&dir, StudyKind::MonteCarlo, &scenario, &jobs, &study)?;
    if complete {
        let written = summary_files(&records, || {
            montecarlo::write(folder.dir(), &scenario, &records).map(Some)
        })?;
        let files = written.as_ref().map_or(0, |w| w.files.len());
        report_study(folder.dir(), files, &records);
        // The summary computed here, not read back from the folder.
        if let Some(w) = written {
            to_stdout(&w.summary);
        }
        check_failures(&records, study.max_failed_share)?;
    } else {
        check_failures(&records, study.max_failed_share)?;
    }
    Ok(())
}
