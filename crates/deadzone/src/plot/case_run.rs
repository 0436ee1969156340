//! What a [`case_figure`](super::case_figure) draws of a run (one definition for the
//! figures and for the build without them).

use crate::trajectory::Trajectory;

/// A run of a case figure.
#[derive(Debug, Clone, Copy)]
pub struct CaseRun<'a> {
    /// Its label in the panel's caption ("deadzone + adaptive fuzzy compensator").
    pub label: &'a str,
    /// Its short name in the width panel's legend ("dzcomp").
    pub name: &'a str,
    /// What it recorded.
    pub trajectory: &'a Trajectory,
    /// Whether its controller estimates the widths (its `d̂` is drawn).
    pub estimates_widths: bool,
}

impl CaseRun<'_> {
    /// The runs whose widths and commands a figure draws: those that estimate the widths, or
    /// the last run when none does (none of no runs).
    pub fn drawn<'r, 'a>(runs: &'r [CaseRun<'a>]) -> Vec<&'r CaseRun<'a>> {
        let mut drawn: Vec<&CaseRun<'a>> = runs.iter().filter(|r| r.estimates_widths).collect();
        if drawn.is_empty() {
            drawn.extend(runs.last());
        }
        drawn
    }
}
