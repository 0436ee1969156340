//! The summary of a Monte Carlo study: `summary.csv`, `stats.csv`, `summary.md`, the
//! histograms and the percentile bands of the error over time ([`write_summary`]), and
//! whether a run's width estimates converged ([`converged`]).

use std::path::{Path, PathBuf};

use crate::output::{write_atomic, OutputError};
use crate::plot;
use crate::scenario::{Condition, Scenario};
use crate::study::csv::records_csv;
use crate::study::metric::Metric;
use crate::study::profile;
use crate::study::record::RunRecord;
use crate::study::stats::Stats;

/// Whether both final estimates are within `tol` (relative) of the true widths.
pub fn converged(r: &RunRecord, tol: f64) -> bool {
    r.metrics.as_ref().is_some_and(|m| {
        (m.final_dhat_plus - r.d[0]).abs() <= tol * r.d[0].abs()
            && (m.final_dhat_minus - r.d[1]).abs() <= tol * r.d[1].abs()
    })
}

/// The summary files of [`write()`](super::write()) but the worst runs', and the text of
/// `summary.md`.
pub(super) fn write_summary(
    dir: &Path,
    s: &Scenario,
    records: &[RunRecord],
) -> Result<(Vec<PathBuf>, String), OutputError> {
    let mc = s.montecarlo.as_ref().expect("planned");
    let output = s.signals().output;
    let mut files = vec![write_atomic(
        &dir.join("summary.csv"),
        records_csv(records).as_bytes(),
    )?];
    let mut groups: Vec<(String, Condition)> = Vec::new();
    for r in records {
        let g = (r.case.clone(), r.condition);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut md = format!(
        "# Monte Carlo: {} draws, seed {}\n\n| case | condition | runs | failed | converged within {} % | metric | mean | median | 5 % | 95 % |\n|---|---|---|---|---|---|---|---|---|---|\n",
        mc.runs,
        mc.seed,
        100.0 * mc.converged_within
    );
    let mut stats_csv = String::from("case,condition,metric,n,mean,median,p5,p95\n");
    let mut bands_csv = profile::bands_csv_header("case,condition");
    let mut buf = crate::output::Shortest::new();
    for (c, k) in &groups {
        let rs: Vec<&RunRecord> = records
            .iter()
            .filter(|r| &r.case == c && r.condition == *k)
            .collect();
        let ok: Vec<&RunRecord> = rs.iter().copied().filter(|r| r.ok()).collect();
        let failed = rs.len() - ok.len();
        let conv = if k.estimates_widths() {
            format!(
                "{:.1} %",
                100.0
                    * ok.iter()
                        .filter(|r| converged(r, mc.converged_within))
                        .count() as f64
                    / rs.len().max(1) as f64
            )
        } else {
            "-".into()
        };
        for (mi, m) in Metric::ALL.iter().enumerate() {
            let st = Stats::of(
                ok.iter()
                    .filter_map(|r| r.metrics.as_ref().map(|mm| m.of(mm))),
            );
            stats_csv += &format!("{c},{k},{m},{}", st.n);
            for v in [st.mean, st.median, st.p5, st.p95] {
                stats_csv.push(',');
                stats_csv += buf.format(v);
            }
            stats_csv.push('\n');
            let lead = if mi == 0 {
                format!("| {c} | {k} | {} | {failed} | {conv} ", rs.len())
            } else {
                "| | | | | ".into()
            };
            md += &format!(
                "{lead}| {m} | {:.3e} | {:.3e} | {:.3e} | {:.3e} |\n",
                st.mean, st.median, st.p5, st.p95
            );
        }
        let values: Vec<f64> = ok
            .iter()
            .filter_map(|r| r.metrics.map(|m| m.rms_last20))
            .collect();
        if !values.is_empty() {
            files.extend(plot::histogram(
                &dir.join(format!("hist_rms_last20_{c}_{k}")),
                &format!(
                    "RMS error over the last 20 %, {c} {k} ({} runs)",
                    values.len()
                ),
                &format!("RMS e, last 20 % {}", output.unit_label()),
                &values,
                30,
            )?);
        }
        if let Some(b) = profile::bands(ok.iter().filter_map(|r| r.profile.as_ref())) {
            bands_csv += &profile::bands_csv(&format!("{c},{k}"), &b);
            files.extend(profile::bands_figure(
                &dir.join(format!("bands_{c}_{k}")),
                &format!(
                    "percentiles of |e| over time across runs, {c} {k} ({} runs)",
                    b.runs
                ),
                &output,
                &b,
            )?);
        }
        if k.estimates_widths() {
            let err: Vec<f64> = ok
                .iter()
                .filter_map(|r| {
                    r.metrics.map(|m| {
                        ((m.final_dhat_plus - r.d[0]) / r.d[0])
                            .abs()
                            .max(((m.final_dhat_minus - r.d[1]) / r.d[1]).abs())
                    })
                })
                .collect();
            if !err.is_empty() {
                let threshold = format!(
                    "converged within {} % (montecarlo.converged_within)",
                    crate::format::number(100.0 * mc.converged_within)
                );
                // The paper's method keeps its file name; the robust mode's names its condition.
                // The title names both.
                let stem = if *k == Condition::Dzcomp {
                    format!("hist_dhat_error_{c}")
                } else {
                    format!("hist_dhat_error_{c}_{k}")
                };
                let title = format!("{c} {k}");
                files.extend(plot::histogram_marked(
                    &dir.join(stem),
                    &format!("largest relative error of the final width estimates, {title}"),
                    "max |dhat - d| / d (relative)",
                    &err,
                    30,
                    Some((mc.converged_within, &threshold)),
                )?);
            }
        }
    }
    md += &crate::study::Failures::of(records).markdown();
    // The jobs are planned again (resolving specs, no run) for the margin's calls.
    if let Ok(jobs) = super::plan(s) {
        if let Some(calls) = super::margin_calls::section(s, &jobs, records) {
            md += &calls;
        }
    }
    files.push(write_atomic(&dir.join("stats.csv"), stats_csv.as_bytes())?);
    files.push(write_atomic(&dir.join("bands.csv"), bands_csv.as_bytes())?);
    files.push(write_atomic(&dir.join("summary.md"), md.as_bytes())?);
    Ok((files, md))
}
