//! `deadzone compare`: the compensation modes compared on a scenario.

use std::path::PathBuf;

use anyhow::{Context, Result};
use deadzone::study::compare;

use super::{load_applicable, progress_bar, to_stdout};

pub(crate) fn compare(file: PathBuf, out: PathBuf) -> Result<()> {
    let scenario = load_applicable(&file)?;
    let bar = progress_bar(compare::total_steps(&scenario)?);
    let runs = compare::compare(&scenario, &|n| bar.inc(n))
        .with_context(|| format!("comparing on {}", file.display()))?;
    bar.finish_and_clear();
    let dir = out.join(&scenario.name).join("compare");
    let files = compare::write(&dir, &runs)?;
    eprintln!("wrote {} files to {}", files.len(), dir.display());
    to_stdout(&compare::table(&runs));
    Ok(())
}
