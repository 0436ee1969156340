//! `deadzone paper`: the paper's scenarios with their runs, tables and figures.

use std::path::PathBuf;

use anyhow::Result;
use deadzone::scenario::{LinearizationKind, Scenario};

use super::run::run_scenarios;
use crate::cli::{Lin, Which};

pub(crate) fn paper(scenario: Which, out: PathBuf, linearization: Lin, npy: bool) -> Result<()> {
    let mut scenarios = match scenario {
        Which::Main => vec![Scenario::main()],
        Which::Paper => vec![Scenario::paper()],
        Which::All => vec![Scenario::main(), Scenario::paper()],
    };
    for s in &mut scenarios {
        s.design.linearization = match linearization {
            Lin::Auto => LinearizationKind::Auto,
            Lin::Hand => LinearizationKind::Hand,
            Lin::Engine => LinearizationKind::Engine,
        };
        s.output.npy |= npy;
    }
    run_scenarios(&scenarios, &out)
}
