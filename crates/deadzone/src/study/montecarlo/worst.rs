//! The worst runs of a Monte Carlo study: chosen in every case and condition
//! ([`worst_runs`]), run again and kept under `worst/` with their figures ([`write_worst`],
//! titled by [`worst_title`]).

use std::path::{Path, PathBuf};

use crate::output::OutputError;
use crate::plot;
use crate::recording::Recording;
use crate::report::save_run_csv;
use crate::run::{execute, RunOptions};
use crate::scenario::{Condition, Scenario};
use crate::study::record::RunRecord;
use crate::study::sweep;

use super::plan::plan;

/// The title of a worst-run figure: `worst run 17: flex, dzcomp — d+ = 0.31 N m,
/// d- = 0.12 N m, plant.I = 1.52 kg m^2`, the drawn values as [`crate::format::number`]
/// writes them, the widths named `d+`, `d-`, every value with its unit where
/// [`sweep::field_unit`] knows one.
pub(crate) fn worst_title(s: &Scenario, r: &RunRecord) -> String {
    let values: Vec<String> = r
        .values
        .iter()
        .map(|(field, v)| {
            let name = match field.as_str() {
                "deadzone.d_plus" => "d+",
                "deadzone.d_minus" => "d-",
                other => other,
            };
            let unit = sweep::field_unit(s, field).map_or(String::new(), |u| format!(" {u}"));
            format!("{name} = {}{unit}", crate::format::number(*v))
        })
        .collect();
    let head = format!("worst run {}: {}, {}", r.index, r.case, r.condition);
    if values.is_empty() {
        head
    } else {
        format!("{head} \u{2014} {}", values.join(", "))
    }
}

/// The `count` worst runs of every case and condition (by RMS over the last 20 %, failures
/// first, then by index), grouped in the order the groups first appear.
pub(crate) fn worst_runs(records: &[RunRecord], count: usize) -> Vec<&RunRecord> {
    let score = |r: &RunRecord| {
        if r.ok() {
            r.metrics.map_or(f64::INFINITY, |m| m.rms_last20)
        } else {
            f64::INFINITY
        }
    };
    let mut groups: Vec<(&str, Condition)> = Vec::new();
    for r in records {
        let g = (r.case.as_str(), r.condition);
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let mut out = Vec::new();
    for (c, k) in groups {
        let mut cand: Vec<&RunRecord> = records
            .iter()
            .filter(|r| r.case == c && r.condition == k)
            .collect();
        cand.sort_by(|a, b| score(b).total_cmp(&score(a)).then(a.index.cmp(&b.index)));
        cand.truncate(count);
        out.extend(cand);
    }
    out
}

/// Re-runs the `count` worst runs of every case and condition (see [`worst_runs`]) and keeps
/// their trajectories and figures under `worst/`.
pub(super) fn write_worst(
    dir: &Path,
    s: &Scenario,
    records: &[RunRecord],
    count: usize,
) -> Result<Vec<PathBuf>, OutputError> {
    let cand = worst_runs(records, count);
    if cand.is_empty() {
        return Ok(Vec::new());
    }
    let Ok(jobs) = plan(s) else {
        return Ok(Vec::new());
    };
    // Side by side: each run writes files of its own (in the order of `cand`).
    let written = crate::parallel::try_map(&cand, |r| {
        let Some(Ok(spec)) = jobs
            .iter()
            .find(|j| j.index == r.index)
            .map(|j| j.spec.as_ref())
        else {
            return Ok(Vec::new());
        };
        // Recorded as a run of `run` is (at most `Recording::LIMIT` rows in memory) and
        // written as one: about `[output] csv_rows` rows.
        let Ok(o) = execute(spec, Recording::bounded(), &RunOptions::default()) else {
            return Ok(Vec::new());
        };
        if o.trajectory.is_empty() {
            return Ok(Vec::new());
        }
        let stem = dir
            .join("worst")
            .join(format!("{:06}_{}", r.index, spec.stem()));
        let mut files = vec![save_run_csv(
            &stem.with_extension("csv"),
            &o,
            s.output.csv_rows,
        )?];
        files.extend(plot::case_figure(
            &stem,
            &worst_title(s, r),
            &spec.signals,
            &[plot::CaseRun {
                label: spec.condition.label(),
                name: spec.condition.name(),
                trajectory: &o.trajectory,
                estimates_widths: true,
            }],
            spec.d(),
        )?);
        Ok::<_, OutputError>(files)
    })?;
    Ok(written.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::super::plan::tests::spec;
    use super::*;
    use crate::run::Status;
    use crate::scenario::studies::MonteCarloSpec;

    /// A worst run's CSV is sized for people as every run's is (about `[output] csv_rows`
    /// rows, the stride of `report::save_run_csv`), not written at the full control rate.
    #[test]
    fn worst_run_csv_keeps_about_csv_rows_rows() {
        let mut s = Scenario::main();
        s.case = vec![crate::scenario::Case::Flexdamp];
        s.condition = vec![Condition::Dzcomp];
        s.output.csv_rows = 100;
        s.montecarlo = Some(MonteCarloSpec {
            runs: 1,
            keep_worst: 1,
            ..spec()
        });
        let job = plan(&s).unwrap().remove(0);
        let steps = job.spec.as_ref().unwrap().experiment.steps;
        assert!(steps > 10_000, "a run of {steps} steps");
        let r = record(job.index, "flexdamp", "dzcomp", Some(1e-3));
        let dir = std::env::temp_dir().join(format!("dz-worst-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let files = write_worst(&dir, &s, &[r], 1).unwrap();
        let csv: Vec<&PathBuf> = files
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "csv"))
            .collect();
        assert_eq!(csv.len(), 1, "{files:?}");
        let rows = std::fs::read_to_string(csv[0]).unwrap().lines().count() - 1;
        let _ = std::fs::remove_dir_all(&dir);
        assert!((50..=102).contains(&rows), "{rows} rows for csv_rows = 100");
    }

    fn record(index: usize, case: &str, condition: &str, rms_last20: Option<f64>) -> RunRecord {
        let condition = match condition {
            "dz" => Condition::Dz,
            "nodz" => Condition::Nodz,
            _ => Condition::Dzcomp,
        };
        RunRecord {
            index,
            values: vec![
                ("deadzone.d_plus".into(), 0.31),
                ("deadzone.d_minus".into(), 0.12),
                ("plant.I".into(), 1.52),
                ("design.kappa".into(), 0.0125),
            ],
            case: case.into(),
            condition,
            d: [0.31, 0.12],
            status: Status::of(rms_last20.is_none().then_some(&())),
            failure: None,
            metrics: rms_last20.map(|r| crate::metrics::Metrics {
                rms: r,
                rms_last20: r,
                max_abs: r,
                max_abs_last20: r,
                iae: r,
                ise: r,
                itae: r,
                final_dhat_plus: 0.3,
                final_dhat_minus: 0.1,
                min_abs_w: 0.0,
                samples: 10,
            }),
            profile: None,
        }
    }

    /// Readable titles: the drawn values as numbers with their units, no debug dump.
    #[test]
    fn worst_titles_read_as_words() {
        let s = Scenario::main();
        let title = worst_title(&s, &record(17, "flex", "dzcomp", Some(1e-3)));
        assert_eq!(
            title,
            "worst run 17: flex, dzcomp \u{2014} d+ = 0.31 N m, d- = 0.12 N m, \
             plant.I = 1.52 kg m^2, design.kappa = 0.0125"
        );
        assert!(!title.contains('(') && !title.contains('"'), "{title}");
        let mut bare = record(3, "flexdamp", "dz", None);
        bare.values.clear();
        assert_eq!(worst_title(&s, &bare), "worst run 3: flexdamp, dz");
    }

    /// Every case and condition gets its own worst runs, worst (failures) first.
    #[test]
    fn worst_runs_of_every_case_and_condition() {
        let records = vec![
            record(0, "flex", "dzcomp", Some(1e-3)),
            record(1, "flex", "dz", Some(1e-2)),
            record(2, "flexdamp", "dzcomp", Some(1e-5)),
            record(3, "flex", "dzcomp", Some(5e-3)),
            record(4, "flex", "dz", Some(2e-2)),
            record(5, "flexdamp", "dzcomp", None),
            record(6, "flex", "dzcomp", Some(2e-3)),
            record(7, "flexdamp", "dzcomp", Some(1e-4)),
        ];
        let worst: Vec<usize> = worst_runs(&records, 2).iter().map(|r| r.index).collect();
        assert_eq!(worst, [3, 6, 4, 1, 5, 7]);
        let one: Vec<usize> = worst_runs(&records, 1).iter().map(|r| r.index).collect();
        assert_eq!(one, [3, 4, 5]);
        assert!(worst_runs(&records, 0).is_empty());
    }
}
