//! `deadzone analyze`: the analysis of a plant (a built-in one or a scenario file's).

use std::path::Path;

use anyhow::{Context, Result};
use deadzone::scenario::Scenario;

use super::{load, to_stdout};

pub(crate) fn analyze(plant: String, along_trajectory: bool) -> Result<()> {
    let scenario = match plant.as_str() {
        "flex" | "flexdamp" | "arm" => {
            let mut s = Scenario::main();
            s.case.retain(|c| plant == "arm" || c.name() == plant);
            s
        }
        file => load(Path::new(file))?,
    };
    let reports = if along_trajectory {
        scenario.analyze_along_trajectory()
    } else {
        scenario.analyze()
    }
    .with_context(|| format!("cannot analyse {plant}"))?;
    for (name, a) in reports {
        to_stdout(&format!("== {name}\n{a}\n\n"));
    }
    Ok(())
}
