//! How well the robustness margin ([`crate::margin`]) tells a Monte Carlo's failing draws
//! beforehand: each run's true plant under the nominal linearizing law is called stable or
//! not from its linearization at `x₀`, and set beside what the run did.

use std::collections::HashMap;

use crate::margin::{abscissa_of, stable};
use crate::scenario::{Condition, Scenario};
use crate::study::job::Job;
use crate::study::record::RunRecord;

/// The conditions whose controller is the nominal linearizing law the margin is about.
fn uses_nominal_law(c: Condition) -> bool {
    matches!(c, Condition::Nodz | Condition::Dz | Condition::Dzcomp)
}

/// The section of `summary.md`, when the study draws plant parameters (`truth.*` or
/// `plant.*`): per case and condition of the paper's law, the runs called unstable and
/// stable against those that failed and ran, and how many it calls right.
pub(super) fn section(s: &Scenario, jobs: &[Job], records: &[RunRecord]) -> Option<String> {
    let mc = s.montecarlo.as_ref()?;
    let draws_plant = mc
        .vary
        .iter()
        .any(|v| v.field.starts_with("truth.") || v.field.starts_with("plant."));
    if !draws_plant {
        return None;
    }
    let mut md = String::from(
        "\n## The robustness margin's calls (docs/tuning.md §3)\n\nEach run's true plant under the nominal linearizing law, linearized at x0: called unstable when max Re eig >= 0, beside whether the run stopped (diverged or met a singular alpha) or ran to the horizon. A loop called stable can still track poorly: see the metrics above.\n\n| case | condition | runs | called unstable, stopped | called unstable, ran | called stable, stopped | called stable, ran | called right |\n|---|---|---|---|---|---|---|---|\n",
    );
    let mut groups: Vec<(String, Condition)> = Vec::new();
    for r in records.iter().filter(|r| uses_nominal_law(r.condition)) {
        let g = (r.case.clone(), r.condition);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    if groups.is_empty() {
        return None;
    }
    // The call depends on the draw's true plant and the nominal design, which the paper's
    // three conditions share: one linearization per draw and case, from its first such job.
    let mut called: HashMap<(usize, &str), Option<bool>> = HashMap::new();
    for j in jobs.iter().filter(|j| uses_nominal_law(j.labels.1)) {
        called
            .entry((j.index, j.labels.0.as_str()))
            .or_insert_with(|| j.spec.as_ref().ok().and_then(abscissa_of).map(stable));
    }
    for (case, cond) in &groups {
        let mut n = [[0usize; 2]; 2];
        for r in records
            .iter()
            .filter(|r| &r.case == case && r.condition == *cond)
        {
            let Some(Some(stable)) = called.get(&(r.index, r.case.as_str())) else {
                continue;
            };
            n[usize::from(*stable)][usize::from(r.ok())] += 1;
        }
        let total: usize = n.iter().flatten().sum();
        md += &format!(
            "| {case} | {cond} | {total} | {} | {} | {} | {} | {} of {total} |\n",
            n[0][0],
            n[0][1],
            n[1][0],
            n[1][1],
            n[0][0] + n[1][1]
        );
    }
    Some(md)
}
