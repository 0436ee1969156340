//! `deadzone montecarlo`: true widths and plant parameters drawn from declared
//! distributions, unknown to the compensator, which keeps its nominal design:
//!
//! ```toml
//! [montecarlo]
//! runs = 1000
//! seed = 1
//!
//! [[montecarlo.vary]]
//! field = "deadzone.d_plus"
//! uniform = [0.1, 0.4]
//!
//! [[montecarlo.vary]]
//! field = "plant.I"
//! normal = { mean = 1.5, sd = 0.1, min = 1.2, max = 1.8 }
//! ```
//!
//! Draw `k` comes from a ChaCha8 generator seeded with `seed` on stream `k`, so every run
//! is reproducible on its own, whatever the thread count, order or shard.

use std::path::{Path, PathBuf};

use crate::output::{write_atomic, OutputError};
use crate::plot;
use crate::recording::Recording;
use crate::report::save_run_csv;
use crate::run::{execute, RunOptions};
use crate::scenario::{
    Condition, FieldPath, Reason, RunSpec, Scenario, ScenarioError, SpecError, Variable,
};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The study table, defined with the scenario schema.
pub use crate::scenario::studies::{Distribution, MonteCarloSpec, Normal, Vary};

use super::{profile, records_csv, runs_with, Job, Metric, RunRecord, Shard, Stats};

/// A uniform `f64` in `[0, 1)` from 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The values of draw `k`: one per `vary` entry, in order.
pub fn draw(spec: &MonteCarloSpec, k: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(k as u64);
    spec.vary
        .iter()
        .map(|v| match v.distribution {
            Distribution::Uniform([lo, hi]) => lo + (hi - lo) * unit(&mut rng),
            Distribution::Normal(n) => loop {
                // Box–Muller; 1 − u ∈ (0, 1] keeps the logarithm finite.
                let (u1, u2) = (1.0 - unit(&mut rng), unit(&mut rng));
                let z = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos();
                let x = n.mean + n.sd * z;
                if (n.min..=n.max).contains(&x) {
                    break x;
                }
            },
        })
        .collect()
}

/// The runs of a Monte Carlo study: draw `k` runs every case and condition, with the true
/// plant and widths drawn and the controller designed for the nominal scenario.
pub fn plan(s: &Scenario) -> Result<Vec<Job>, ScenarioError> {
    plan_shard(s, Shard::ALL)
}

/// The jobs of `shard` only, as [`plan`] plans them (the same indices, values and specs):
/// a draw is resolved into its runs only when one of them belongs to the shard, so each of
/// the shards of a large study (`--shard i/N`) sets up about `1/N` of the runs instead of
/// every one. The checks of the whole study (the `[montecarlo]` table, every `vary` field)
/// are made in every shard.
pub fn plan_shard(s: &Scenario, shard: Shard) -> Result<Vec<Job>, ScenarioError> {
    let mc = s
        .montecarlo
        .as_ref()
        .ok_or_else(|| ScenarioError::Invalid {
            field: FieldPath::new("montecarlo"),
            reason: "declare a [montecarlo] table with [[montecarlo.vary]] entries".into(),
        })?;
    mc.check()?;
    let mut nominal = s.clone();
    nominal.montecarlo = None;
    let base = nominal.runs()?;
    // Every field is resolved once (an offset of `[truth]` is added, and names a parameter).
    let variables: Vec<Variable> = mc
        .vary
        .iter()
        .enumerate()
        .map(|(i, v)| {
            Variable::resolve(&nominal, &v.field).map_err(|e| ScenarioError::Invalid {
                field: FieldPath::new("montecarlo")
                    .key("vary")
                    .index(i)
                    .key("field"),
                reason: Reason::Other(e.to_string()),
            })
        })
        .collect::<Result<_, _>>()?;
    let per = base.len();
    let mut jobs = Vec::with_capacity((mc.runs * per).div_ceil(shard.count));
    for k in 0..mc.runs {
        if !(0..per).any(|j| shard.owns(k * per + j)) {
            continue;
        }
        let x = draw(mc, k);
        let specs = runs_with(&nominal, &variables, &x);
        let values: Vec<(String, f64)> = mc.vary.iter().map(|v| v.field.clone()).zip(x).collect();
        for j in (0..per).filter(|j| shard.owns(k * per + j)) {
            let spec = specs
                .as_ref()
                .map_err(Clone::clone)
                .and_then(|v| with_nominal_design(&v[j], &base[j]).map_err(|e| e.to_string()));
            jobs.push(Job {
                index: k * per + j,
                values: values.clone(),
                spec,
                labels: (base[j].case().to_string(), base[j].condition),
            });
        }
    }
    Ok(jobs)
}

/// The drawn run with the controller of the nominal run: its whole design (gains, reference
/// model, compensator, linearization) and the plant it is designed for (the scenario's
/// plant; with `[truth]` the nominal plant, not the truth) for the linearizing law.
fn with_nominal_design(drawn: &RunSpec, nominal: &RunSpec) -> Result<RunSpec, SpecError> {
    let mut parts = drawn.clone().into_parts();
    parts.design = nominal.design.clone();
    parts.nominal = Some(nominal.nominal_plant().clone());
    RunSpec::new(parts)
}

/// Whether both final estimates are within `tol` (relative) of the true widths.
pub fn converged(r: &RunRecord, tol: f64) -> bool {
    r.metrics.as_ref().is_some_and(|m| {
        (m.final_dhat_plus - r.d[0]).abs() <= tol * r.d[0].abs()
            && (m.final_dhat_minus - r.d[1]).abs() <= tol * r.d[1].abs()
    })
}

/// Writes `summary.csv` (one row per run), `stats.csv` and `summary.md` (mean, median,
/// 5/95 % of every metric per case and condition, convergence rate, failures),
/// histograms, the percentile bands of the error over time (`bands.csv`, one row per case,
/// condition and time bin, and the figures `bands_<case>_<condition>`, see
/// [`profile`]), and the worst runs' trajectories and figures under `worst/`.
///
/// Returns the files and the text of `summary.md`, as computed here (to print it, never
/// read it back: the folder is another process's once this one has released it).
pub fn write(dir: &Path, s: &Scenario, records: &[RunRecord]) -> Result<Written, OutputError> {
    let mc = s.montecarlo.as_ref().expect("planned");
    // The worst runs are run again while the summary's figures are drawn.
    let (summary, worst) = crate::parallel::join(
        || write_summary(dir, s, records),
        || write_worst(dir, s, records, mc.keep_worst),
    );
    let (mut files, summary) = summary?;
    files.extend(worst?);
    Ok(Written { files, summary })
}

/// The summary files of [`write()`] but the worst runs', and the text of `summary.md`.
fn write_summary(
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
                let (stem, title) = if *k == Condition::Dzcomp {
                    (format!("hist_dhat_error_{c}"), c.to_string())
                } else {
                    (format!("hist_dhat_error_{c}_{k}"), format!("{c} {k}"))
                };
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
    let failures: Vec<&RunRecord> = records.iter().filter(|r| !r.ok()).collect();
    if !failures.is_empty() {
        md += "\n## Failed runs\n\n| index | case | condition | values | reason |\n|---|---|---|---|---|\n";
        for r in failures.iter().take(50) {
            md += &format!(
                "| {} | {} | {} | {:?} | {} |\n",
                r.index,
                r.case,
                r.condition,
                r.values,
                r.failure.as_deref().unwrap_or("")
            );
        }
    }
    files.push(write_atomic(&dir.join("stats.csv"), stats_csv.as_bytes())?);
    files.push(write_atomic(&dir.join("bands.csv"), bands_csv.as_bytes())?);
    files.push(write_atomic(&dir.join("summary.md"), md.as_bytes())?);
    Ok((files, md))
}

/// What [`write()`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The files.
    pub files: Vec<PathBuf>,
    /// The text of `summary.md`.
    pub summary: String,
}

/// The title of a worst-run figure: `worst run 17: flex, dzcomp — d+ = 0.31 N m,
/// d- = 0.12 N m, plant.I = 1.52 kg m^2`, the drawn values as [`crate::format::number`]
/// writes them, the widths named `d+`, `d-`, every value with its unit where
/// [`super::sweep::field_unit`] knows one.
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
            let unit =
                super::sweep::field_unit(s, field).map_or(String::new(), |u| format!(" {u}"));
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
fn write_worst(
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
    use super::*;
    use crate::run::Status;

    fn spec() -> MonteCarloSpec {
        MonteCarloSpec {
            runs: 10,
            seed: 7,
            converged_within: 0.05,
            keep_worst: 1,
            vary: vec![
                Vary {
                    field: "deadzone.d_plus".into(),
                    distribution: Distribution::Uniform([0.1, 0.3]),
                },
                Vary {
                    field: "plant.I".into(),
                    distribution: Distribution::Normal(Normal {
                        mean: 1.5,
                        sd: 0.1,
                        min: 1.4,
                        max: 1.6,
                    }),
                },
            ],
        }
    }

    #[test]
    fn draws_are_reproducible_and_in_range() {
        let s = spec();
        for k in 0..200 {
            let a = draw(&s, k);
            assert_eq!(a, draw(&s, k));
            assert!((0.1..0.3).contains(&a[0]) && (1.4..=1.6).contains(&a[1]));
        }
        assert_ne!(draw(&s, 0), draw(&s, 1));
    }

    #[test]
    fn design_fields_cannot_be_drawn() {
        let mut s = spec();
        s.vary[0].field = "design.lambda".into();
        assert!(s
            .check()
            .unwrap_err()
            .to_string()
            .contains("montecarlo.vary[0].field"));
    }

    /// A shard's plan is the whole plan's jobs of that shard, index, values, labels and spec
    /// alike, for shard counts that do and do not divide the number of jobs (2 cases × 2
    /// conditions × 5 draws); a bad study is refused by every shard.
    #[test]
    fn a_shard_plans_exactly_its_jobs_of_the_whole_plan() {
        let mut s = Scenario::main();
        s.condition = vec![Condition::Dz, Condition::Dzcomp];
        s.montecarlo = Some(MonteCarloSpec { runs: 5, ..spec() });
        let whole = plan(&s).unwrap();
        assert_eq!(whole.len(), 20);
        for count in [1, 3, 4, 7, 16, 40] {
            let mut seen = 0;
            for index in 0..count {
                let shard = Shard { index, count };
                let mine = plan_shard(&s, shard).unwrap();
                let expected: Vec<&Job> = whole.iter().filter(|j| shard.owns(j.index)).collect();
                assert_eq!(mine.len(), expected.len(), "shard {index}/{count}");
                for (a, b) in mine.iter().zip(expected) {
                    assert_eq!(a.index, b.index);
                    assert_eq!(a.values, b.values);
                    assert_eq!(a.labels, b.labels);
                    assert_eq!(a.spec, b.spec, "job {}", a.index);
                }
                seen += mine.len();
            }
            assert_eq!(
                seen,
                whole.len(),
                "every job in exactly one of {count} shards"
            );
        }
        s.montecarlo.as_mut().unwrap().vary[0].field = "plant.nonsense".into();
        let shard = Shard {
            index: 5,
            count: 16,
        };
        assert!(plan_shard(&s, shard).is_err());
    }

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
