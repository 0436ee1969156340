//! Studies: many closed-loop runs of one scenario file, in parallel, recorded run by run.
//!
//! - [`compare`]: the adaptive fuzzy compensator against the baselines on one scenario;
//! - [`sweep`]: a grid over numeric scenario fields;
//! - [`montecarlo`]: true widths and plant parameters drawn from distributions, unknown to
//!   the compensator, which keeps its nominal design.
//!
//! Every run of a sweep or Monte Carlo study is a [`RunRecord`] written atomically to
//! `runs/<index>.json` as soon as it is done, so an interrupted study leaves only whole
//! files, and `--resume` skips the runs it already has. `--shard i/N` runs the indices
//! `k ≡ i (mod N)`; [`merge`] joins shard folders, and the summary is computed from the
//! records sorted by index, so the merged result equals a single-machine run bit for bit.

pub mod compare;
pub mod montecarlo;
pub mod sweep;

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::metrics::Metrics;
use crate::output::{write_atomic, OutputError};
use crate::run::execute_into;
use crate::scenario::{RunSpec, Scenario, ScenarioError};
use crate::trajectory::Trajectory;

/// Errors of a study.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The study definition is invalid.
    #[error("{0}")]
    Scenario(#[from] ScenarioError),
    /// Output failed.
    #[error("{0}")]
    Output(#[from] OutputError),
    /// A shard argument or folder is invalid.
    #[error("{0}")]
    Invalid(String),
}

/// A slice of a study: the runs with index `k ≡ index (mod count)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `i`, from 0.
    pub index: usize,
    /// `N`.
    pub count: usize,
}

impl Shard {
    /// The whole study.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/N` (`0 ≤ i < N`).
    pub fn parse(s: &str) -> Result<Self, StudyError> {
        let bad =
            || StudyError::Invalid(format!("--shard: expected i/N with 0 <= i < N, got {s:?}"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }

    /// Whether run `k` belongs to this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index
    }
}

/// One planned run of a study.
#[derive(Debug, Clone)]
pub struct Job {
    /// Its index in the study (stable across threads, shards and resumes).
    pub index: usize,
    /// The study variables of this run (`field = value`).
    pub values: Vec<(String, f64)>,
    /// The run, or why it could not be set up.
    pub spec: Result<RunSpec, String>,
    /// `(case, condition)` of the run, also when it could not be set up.
    pub labels: (String, String),
}

/// What is kept of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Index in the study.
    pub index: usize,
    /// The study variables of this run.
    pub values: Vec<(String, f64)>,
    /// Case.
    pub case: String,
    /// Condition.
    pub condition: String,
    /// True widths `[d₊, d₋]` of the run.
    pub d: [f64; 2],
    /// `"ok"` or `"failed"`.
    pub status: String,
    /// The failure, in words.
    pub failure: Option<String>,
    /// Metrics of what was computed (absent if nothing was).
    pub metrics: Option<Metrics>,
}

impl RunRecord {
    /// Whether the run completed.
    pub fn ok(&self) -> bool {
        self.status == "ok"
    }
}

/// Runs `job` and records it.
pub fn record(job: &Job, progress: &(dyn Fn(u64) + Sync)) -> RunRecord {
    let failed = |reason: String, case: String, condition: String, d: [f64; 2]| RunRecord {
        index: job.index,
        values: job.values.clone(),
        case,
        condition,
        d,
        status: "failed".into(),
        failure: Some(reason),
        metrics: None,
    };
    let spec = match &job.spec {
        Ok(s) => s,
        Err(e) => {
            return failed(
                e.clone(),
                job.labels.0.clone(),
                job.labels.1.clone(),
                [f64::NAN; 2],
            )
        }
    };
    let (case, condition) = (spec.case.clone(), spec.condition.name().to_string());
    // A study keeps only the metrics of a run, so each thread records every run into the
    // same buffer: no allocation and no fresh memory after the first run.
    thread_local! {
        static BUFFER: std::cell::RefCell<Trajectory> = std::cell::RefCell::default();
    }
    let buffer = BUFFER.with(|b| std::mem::take(&mut *b.borrow_mut()));
    match execute_into(spec, progress, buffer) {
        Err(e) => failed(e.to_string(), case, condition, spec.d),
        Ok(o) => {
            let record = RunRecord {
                index: job.index,
                values: job.values.clone(),
                case,
                condition,
                d: spec.d,
                status: if o.failure.is_some() { "failed" } else { "ok" }.into(),
                failure: o.failure.as_ref().map(|f| f.to_string()),
                metrics: (!o.trajectory.is_empty()).then_some(o.metrics),
            };
            BUFFER.with(|b| *b.borrow_mut() = o.trajectory);
            record
        }
    }
}

/// The record file of run `index`.
pub fn record_path(dir: &Path, index: usize) -> PathBuf {
    dir.join("runs").join(format!("{index:06}.json"))
}

/// Runs the jobs of `shard` (skipping those already recorded in `dir` when `resume`) in
/// parallel, writing each record as it completes; returns this shard's records by index.
pub fn run_jobs(
    dir: &Path,
    jobs: &[Job],
    shard: Shard,
    resume: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RunRecord>, StudyError> {
    let mine: Vec<&Job> = jobs.iter().filter(|j| shard.owns(j.index)).collect();
    let records: Result<Vec<RunRecord>, StudyError> = mine
        .par_iter()
        .map(|job| {
            let path = record_path(dir, job.index);
            if resume {
                if let Some(r) = read_record(&path) {
                    if let Ok(s) = &job.spec {
                        progress(s.steps as u64 + 1);
                    }
                    return Ok(r);
                }
            }
            let r = record(job, progress);
            let json = serde_json::to_string_pretty(&r).expect("records serialize");
            write_atomic(&path, json.as_bytes())?;
            Ok(r)
        })
        .collect();
    let mut records = records?;
    records.sort_by_key(|r| r.index);
    Ok(records)
}

fn read_record(path: &Path) -> Option<RunRecord> {
    let text = std::fs::read_to_string(path).ok()?;
    serde_json::from_str(&text).ok()
}

/// Reads every record under `dir/runs`, sorted by index.
pub fn read_records(dir: &Path) -> Result<Vec<RunRecord>, StudyError> {
    let runs = dir.join("runs");
    let entries = std::fs::read_dir(&runs)
        .map_err(|e| StudyError::Invalid(format!("cannot read {}: {e}", runs.display())))?;
    let mut out = Vec::new();
    for e in entries.flatten() {
        let p = e.path();
        if p.extension().is_some_and(|x| x == "json") {
            out.push(read_record(&p).ok_or_else(|| {
                StudyError::Invalid(format!("{} is not a run record", p.display()))
            })?);
        }
    }
    out.sort_by_key(|r| r.index);
    Ok(out)
}

/// Total control steps of the jobs of `shard` (for a progress bar).
pub fn total_steps(jobs: &[Job], shard: Shard) -> u64 {
    jobs.iter()
        .filter(|j| shard.owns(j.index))
        .filter_map(|j| j.spec.as_ref().ok())
        .map(|s| s.steps as u64 + 1)
        .sum()
}

/// Sets the numeric field at `path` (`deadzone.d_plus`, `plant.I`, `model.params.k`, …) of
/// a scenario, through its TOML form so that every numeric field is reachable.
pub fn set_field(s: &Scenario, path: &str, value: f64) -> Result<Scenario, ScenarioError> {
    let bad = |reason: String| ScenarioError::Invalid {
        field: path.to_string(),
        reason,
    };
    let mut root = toml::Value::try_from(s).expect("a scenario serializes");
    let mut node = &mut root;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let table = node
            .as_table_mut()
            .ok_or_else(|| bad(format!("{} is not a table", parts[..i].join("."))))?;
        node = table
            .get_mut(*part)
            .ok_or_else(|| bad("no such field in the scenario (give it a value in the file first if it is optional)".into()))?;
    }
    *node = match node {
        toml::Value::Float(_) => toml::Value::Float(value),
        toml::Value::Integer(_) if value.fract() == 0.0 && value.abs() < 9e15 => {
            toml::Value::Integer(value as i64)
        }
        toml::Value::Integer(_) => return Err(bad(format!("is a whole number; {value} is not"))),
        _ => return Err(bad("is not a number".into())),
    };
    let text = toml::to_string(&root).expect("serializes");
    Scenario::from_toml(&text)
}

/// The runs of `s` with the study variables `values` set: the scenario's runs, or why the
/// values make it invalid (the run is then recorded as failed and the study goes on).
pub fn runs_with(s: &Scenario, values: &[(String, f64)]) -> Result<Vec<RunSpec>, String> {
    let mut sc = s.clone();
    for (f, v) in values {
        sc = set_field(&sc, f, *v).map_err(|e| e.to_string())?;
    }
    sc.runs().map_err(|e| e.to_string())
}

/// Mean, median, 5 % and 95 % quantiles (linear interpolation) of the finite values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Number of finite values.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// 95 % quantile.
    pub p95: f64,
}

impl Stats {
    /// The statistics of `values` (NaN where there is no finite value).
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            if v.is_empty() {
                return f64::NAN;
            }
            let pos = p * (v.len() - 1) as f64;
            let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (pos - lo as f64)
        };
        Self {
            n: v.len(),
            mean: if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            },
            median: q(0.5),
            p5: q(0.05),
            p95: q(0.95),
        }
    }
}

/// The metric columns of a summary, by name.
pub const METRICS: [&str; 10] = [
    "rms",
    "rms_last20",
    "max_abs",
    "max_abs_last20",
    "iae",
    "ise",
    "itae",
    "final_dhat_plus",
    "final_dhat_minus",
    "min_abs_w",
];

/// The value of the metric `name` (see [`METRICS`]).
pub fn metric(m: &Metrics, name: &str) -> f64 {
    match name {
        "rms" => m.rms,
        "rms_last20" => m.rms_last20,
        "max_abs" => m.max_abs,
        "max_abs_last20" => m.max_abs_last20,
        "iae" => m.iae,
        "ise" => m.ise,
        "itae" => m.itae,
        "final_dhat_plus" => m.final_dhat_plus,
        "final_dhat_minus" => m.final_dhat_minus,
        "min_abs_w" => m.min_abs_w,
        _ => f64::NAN,
    }
}

/// The records as CSV: index, the study variables, case, condition, true widths, status,
/// every metric, and the failure reason.
pub fn records_csv(records: &[RunRecord]) -> String {
    let names: Vec<&str> = records
        .first()
        .map(|r| r.values.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let mut s = String::from("index");
    for n in &names {
        s += &format!(",{n}");
    }
    s += ",case,condition,d_plus,d_minus,status";
    for m in METRICS {
        s += &format!(",{m}");
    }
    s += ",failure\n";
    let mut buf = ryu::Buffer::new();
    for r in records {
        s += &r.index.to_string();
        for (_, v) in &r.values {
            s.push(',');
            s += buf.format(*v);
        }
        s += &format!(",{},{},", r.case, r.condition);
        s += buf.format(r.d[0]);
        s.push(',');
        s += buf.format(r.d[1]);
        s += &format!(",{}", r.status);
        for m in METRICS {
            s.push(',');
            if let Some(x) = r.metrics.as_ref().map(|mm| metric(mm, m)) {
                s += buf.format(x);
            }
        }
        s.push(',');
        if let Some(f) = &r.failure {
            s += &format!("\"{}\"", f.replace('"', "'"));
        }
        s.push('\n');
    }
    s
}

/// Writes the study definition beside its records, so that shards can be checked and merged.
/// With `resume`, a folder that holds another study's records is an error (its runs would
/// be taken for this study's).
pub fn write_definition(dir: &Path, scenario: &Scenario, resume: bool) -> Result<(), StudyError> {
    let path = dir.join("study.toml");
    let text = scenario.to_toml();
    if resume {
        if let Ok(old) = std::fs::read_to_string(&path) {
            if old != text {
                return Err(StudyError::Invalid(format!(
                    "--resume: {} holds another study (its study.toml differs); use another --out",
                    dir.display()
                )));
            }
        }
    }
    write_atomic(&path, text.as_bytes())?;
    Ok(())
}

/// Joins the records of shard folders into `out` (checking that all shards ran the same
/// study) and returns the study definition and all records by index.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(Scenario, Vec<RunRecord>), StudyError> {
    let mut definition: Option<String> = None;
    let mut all = Vec::new();
    for dir in shards {
        let path = dir.join("study.toml");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| StudyError::Invalid(format!("{}: {e}", path.display())))?;
        match &definition {
            None => definition = Some(text),
            Some(d) if *d != text => {
                return Err(StudyError::Invalid(format!(
                    "{} defines another study than {}",
                    dir.display(),
                    shards[0].display()
                )))
            }
            Some(_) => {}
        }
        all.extend(read_records(dir)?);
    }
    let text = definition.ok_or_else(|| StudyError::Invalid("no shard folder given".into()))?;
    let scenario = Scenario::from_toml(&text)?;
    // Only this study's runs: a folder reused for a larger study may hold more.
    let planned = if scenario.montecarlo.is_some() {
        montecarlo::plan(&scenario)?.len()
    } else {
        sweep::plan(&scenario)?.len()
    };
    all.retain(|r| r.index < planned);
    all.sort_by_key(|r| r.index);
    all.dedup_by_key(|r| r.index);
    if all.len() != planned {
        return Err(StudyError::Invalid(format!(
            "the shards hold {} of the study's {planned} runs; run the missing shards (or --resume them) first",
            all.len()
        )));
    }
    for r in &all {
        let json = serde_json::to_string_pretty(r).expect("records serialize");
        write_atomic(&record_path(out, r.index), json.as_bytes())?;
    }
    write_atomic(&out.join("study.toml"), text.as_bytes())?;
    Ok((scenario, all))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition() {
        let s = Shard::parse("1/3").unwrap();
        assert!(s.owns(4) && !s.owns(3));
        assert!(Shard::parse("3/3").is_err() && Shard::parse("x").is_err());
    }

    #[test]
    fn stats_known() {
        let s = Stats::of([1.0, 2.0, 3.0, 4.0, 5.0, f64::NAN]);
        assert_eq!((s.n, s.mean, s.median), (5, 3.0, 3.0));
        assert!((s.p5 - 1.2).abs() < 1e-12 && (s.p95 - 4.8).abs() < 1e-12);
    }

    #[test]
    fn set_any_numeric_field() {
        let s = Scenario::main();
        let t = set_field(&s, "deadzone.d_plus", 0.3).unwrap();
        assert_eq!(t.deadzone.d_plus, 0.3);
        let t = set_field(&s, "plant.I", 2.0).unwrap();
        assert_eq!(t.plant.i, 2.0);
        let t = set_field(&s, "sim.substeps", 2.0).unwrap();
        assert_eq!(t.sim.substeps, 2);
        assert!(set_field(&s, "sim.substeps", 2.5).is_err());
        assert!(set_field(&s, "deadzone.width", 1.0)
            .unwrap_err()
            .to_string()
            .contains("deadzone.width"));
        assert!(set_field(&s, "name", 1.0).is_err());
    }
}
