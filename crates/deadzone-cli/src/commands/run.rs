//! `deadzone run`: the runs of a scenario file, with their tables and figures.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use deadzone::output::OutputError;
use deadzone::recording::{NpyStreams, Recording};
use deadzone::report::{metrics_table, theorem_table, write_scenario_with};
use deadzone::run::{execute_all, RunError, RunOptions};
use deadzone::run_folder::RunFolder;
use deadzone::scenario::RunSpec;
use deadzone::scenario::{LinearizationKind, Scenario};

use super::{load, load_applicable, progress_bar, to_stdout};
use crate::exit::RunsFailed;

pub(crate) fn run(file: PathBuf, out: PathBuf, npy: bool) -> Result<()> {
    let scenario = load(&file)?;
    if scenario.model.as_ref().is_some_and(|m| m.is_multi()) {
        if npy {
            anyhow::bail!("--npy: not built for a plant of several inputs yet (docs/mimo.md)");
        }
        return run_square_file(&scenario, &out)
            .with_context(|| format!("scenario file {}", file.display()));
    }
    let mut scenario = load_applicable(&file)?;
    scenario.output.npy |= npy;
    run_scenarios(&[scenario], &out).with_context(|| format!("scenario file {}", file.display()))
}

pub(crate) fn run_scenarios(scenarios: &[Scenario], out: &Path) -> Result<()> {
    let mut specs = Vec::new();
    for s in scenarios {
        specs.push(
            s.runs()
                .with_context(|| format!("scenario {:?} is not runnable", s.name))?,
        );
    }
    let total: u64 = specs
        .iter()
        .flatten()
        .map(|r| r.experiment.steps as u64 + 1)
        .sum();
    // Each scenario's folder is written as one set (deadzone::run_folder): locked against a
    // second writer, and an output folder that cannot be written is found before any run.
    let mut folders = Vec::with_capacity(scenarios.len());
    for s in scenarios {
        folders.push(RunFolder::open(out, &s.name).with_context(|| {
            format!(
                "cannot write the runs of {:?} into {}",
                s.name,
                out.display()
            )
        })?);
    }
    let roots: Vec<(&str, PathBuf)> = (scenarios.iter().zip(&folders))
        .map(|(s, f)| (s.name.as_str(), f.root().to_path_buf()))
        .collect();
    let bar = progress_bar(total);
    // All runs of all scenarios in one parallel batch, so short and long runs share the cores.
    let all: Vec<_> = specs.iter().flatten().cloned().collect();
    // Each run keeps a bounded recording (the figures and the CSV come from it) and, when
    // asked, streams every instant to .npy files as it goes.
    let recording = |spec: &RunSpec| -> Result<Recording, RunError> {
        let rec = Recording::bounded();
        let npy = scenarios
            .iter()
            .find(|s| s.name == spec.scenario)
            .is_some_and(|s| s.output.npy);
        if !npy {
            return Ok(rec);
        }
        let root = roots
            .iter()
            .find(|(name, _)| *name == spec.scenario)
            .map_or(out, |(_, root)| root.as_path());
        let dir = root.join(&spec.scenario).join(spec.stem());
        let streams = NpyStreams::create(&dir, &spec.signals).map_err(|e| match e {
            OutputError::Io { path, source } => RunError::Output {
                path,
                reason: source.to_string(),
            },
            OutputError::Plot { path, reason } => RunError::Output { path, reason },
        })?;
        Ok(rec.with_npy(streams))
    };
    let progress = |n| bar.inc(n);
    let options = RunOptions::default().progress(&progress);
    let mut outcomes = execute_all(&all, &recording, &options).context("running the scenarios")?;
    let mut failed = 0;
    let mut tables = String::new();
    for ((s, runs), folder) in scenarios.iter().zip(&specs).zip(folders) {
        let rest = outcomes.split_off(runs.len());
        let these = std::mem::replace(&mut outcomes, rest);
        bar.set_message(format!("writing {}", s.name));
        // Theorem 1's bound of each case (none where the analysis cannot give it).
        let guarantees = s.guarantees().unwrap_or_default();
        let files = write_scenario_with(folder.root(), s, &these, &guarantees)
            .with_context(|| format!("writing the outputs of scenario {:?}", s.name))?;
        folder
            .commit()
            .with_context(|| format!("putting the outputs of scenario {:?} in place", s.name))?;
        failed += these.iter().filter(|o| o.failure.is_some()).count();
        for o in these
            .iter()
            .filter_map(|o| o.failure.as_ref().map(|f| (o, f)))
        {
            bar.suspend(|| {
                eprintln!(
                    "warning: {} {}: {}",
                    s.name,
                    o.0.spec.stem(),
                    o.1.describe(&o.0.spec.signals)
                )
            });
        }
        // A case whose runs all stopped before their second control instant has no time span
        // to draw: its figures are skipped (CSV and JSON are written).
        let mut cases: Vec<&str> = Vec::new();
        for o in &these {
            if !cases.contains(&o.spec.case()) {
                cases.push(o.spec.case());
            }
        }
        for case in cases {
            if these
                .iter()
                .filter(|o| o.spec.case() == case)
                .all(|o| o.trajectory.len() < 2)
            {
                bar.suspend(|| {
                    eprintln!(
                        "note: {} {case}: no figures, every run stopped before its second control instant",
                        s.name
                    )
                });
            }
        }
        tables += &metrics_table(&these);
        if these
            .iter()
            .any(|o| deadzone::guarantee::run::covered(&o.spec))
        {
            for g in &guarantees {
                tables += &format!("\n{} {}: {g}\n", s.name, g.plant);
            }
            tables += &format!("\n{}", theorem_table(&these, &guarantees));
        }
        // The main scenario, however it is linearized, is checked against docs/scenario.md.
        let mut plain = s.clone();
        plain.design.linearization = LinearizationKind::Auto;
        if plain == Scenario::main() {
            let bad = deadzone::acceptance::mismatches(&these);
            tables += &if bad.is_empty() {
                "\nmain: every row matches docs/scenario.md's acceptance table to the digits it gives.\n"
                    .to_string()
            } else {
                format!(
                    "\nmain: differs from docs/scenario.md's acceptance table:\n  {}\n",
                    bad.join("\n  ")
                )
            };
        }
        let npy_files: usize = these.iter().map(|o| o.npy.len()).sum();
        bar.suspend(|| {
            eprintln!(
                "wrote {} files to {}",
                files.len() + npy_files,
                out.join(&s.name).display()
            )
        });
    }
    bar.finish_and_clear();
    to_stdout(&tables);
    if failed > 0 {
        return Err(RunsFailed {
            failed,
            total: all.len(),
            what: "stopped early; their partial trajectories were written".into(),
            first: String::new(),
        }
        .into());
    }
    Ok(())
}

/// The runs of a scenario whose plant has several inputs (docs/mimo.md): every condition,
/// its CSV, JSON and figure, `metrics.md`, printed as well.
fn run_square_file(scenario: &Scenario, out: &Path) -> Result<()> {
    let runs = deadzone::mimo::run_square(scenario)
        .with_context(|| format!("scenario {:?} is not runnable", scenario.name))?;
    let folder = RunFolder::open(out, &scenario.name).with_context(|| {
        format!(
            "cannot write the runs of {:?} into {}",
            scenario.name,
            out.display()
        )
    })?;
    let files = deadzone::mimo::output::write_square(folder.root(), scenario, &runs)
        .with_context(|| format!("writing the outputs of scenario {:?}", scenario.name))?;
    folder.commit().with_context(|| {
        format!(
            "putting the outputs of scenario {:?} in place",
            scenario.name
        )
    })?;
    let failed: Vec<&str> = runs
        .runs
        .iter()
        .filter_map(|r| r.failure.as_deref())
        .collect();
    for (r, f) in runs
        .runs
        .iter()
        .filter_map(|r| r.failure.as_ref().map(|f| (r, f)))
    {
        eprintln!("warning: {} {}: {f}", scenario.name, r.condition.name());
    }
    eprintln!(
        "wrote {} files to {}",
        files.len(),
        out.join(&scenario.name).display()
    );
    to_stdout(&deadzone::mimo::output::metrics_table(&runs));
    if !failed.is_empty() {
        return Err(RunsFailed {
            failed: failed.len(),
            total: runs.runs.len(),
            what: "stopped early; their partial trajectories were written".into(),
            first: String::new(),
        }
        .into());
    }
    Ok(())
}
