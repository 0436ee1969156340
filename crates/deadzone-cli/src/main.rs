//! `deadzone`: the command-line interface, a thin layer over the `deadzone` library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use deadzone::report::{metrics_table, write_scenario};
use deadzone::run::execute_all;
use deadzone::scenario::{LinearizationKind, Scenario};
use deadzone::study::{self, compare, montecarlo, sweep, Metric, StudyFolder, StudyKind};
use indicatif::{ProgressBar, ProgressStyle};

/// The exit codes, listed after `--help` (and in the README's "Exit codes").
const EXIT_CODES: &str = "\
Exit codes:
  0  success
  1  an internal error (a bug: please report it)
  2  bad input: a command-line argument, a scenario file that does not parse or has an
     impossible value, a plant the method does not apply to (the analysis verdict), or an
     output folder refused (another study's records, a lock held by another process)
  3  I/O failure: a file or folder that cannot be read or written
  4  a run diverged or stopped early (run, paper: any run; sweep, montecarlo, merge:
     every run, or more than --max-failed-share of them); outputs are still written";

/// Adaptive fuzzy-logic deadzone compensation of feedback-linearizable plants.
#[derive(Debug, Parser)]
#[command(name = "deadzone", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Reproduce the paper's experiments (flexible-joint arm, with and without damping, each
    /// without deadzone, with deadzone, and with the adaptive fuzzy compensator): CSV and
    /// JSON per run, figures like the paper's Fig. 4 and 5, and a metrics table.
    Paper {
        /// Which built-in scenario of docs/scenario.md: `main` (18 s period, 72 s), `paper`
        /// (the paper's literal 1800 s sine, 1.8 M steps a run) or `all`.
        #[arg(long, value_enum, default_value_t = Which::Main)]
        scenario: Which,
        /// Output folder; each scenario writes into `<OUT>/<scenario>/`.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// How T(x), alpha and beta are computed: the hand-coded forms of docs/errata.md part B
        /// (`hand`, the default through `auto`) or automatic Lie derivatives (`engine`).
        #[arg(long, value_enum, default_value_t = Lin::Auto)]
        linearization: Lin,
    },
    /// Can the method be applied to a plant? Relative degree, α and β at the initial state,
    /// det ∂T/∂x and its condition number, singular points over the sampled region
    /// (`[analysis]` in the file), the zero dynamics' eigenvalues, and a verdict.
    Analyze {
        /// A scenario file (its `[model]`, or the arm), or a built-in plant: `flex`,
        /// `flexdamp` or `arm` (both cases).
        plant: String,
        /// Sample the region along the closed-loop trajectory (condition `nodz`) instead of
        /// the box `[analysis] lo, hi`.
        #[arg(long)]
        along_trajectory: bool,
    },
    /// Compare the adaptive fuzzy compensator with the baselines on one scenario: no
    /// deadzone, uncompensated, fixed inverse with the true and with the nominal widths, and
    /// the adaptive compensator with crisp and tanh memberships. Writes a table and overlays
    /// of the error and of u into `<OUT>/<name>/compare/`.
    Compare {
        /// The scenario file.
        file: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
    },
    /// Run the grid of the file's `[[sweep]]` axes: one summary row per run in
    /// `<OUT>/<name>/sweep/summary.csv`, a line plot (one axis) or heat maps (two axes).
    Sweep {
        /// The scenario file with `[[sweep]]` axes.
        file: PathBuf,
        #[command(flatten)]
        study: StudyArgs,
        /// The metric plotted (checked before anything runs).
        #[arg(long, default_value = "rms_last20", value_parser = metric_parser())]
        metric: Metric,
    },
    /// Run the file's `[montecarlo]` study: widths and plant parameters drawn per run, the
    /// controller keeping its nominal design. Statistics, histograms and the worst runs go to
    /// `<OUT>/<name>/montecarlo/`.
    Montecarlo {
        /// The scenario file with a `[montecarlo]` table.
        file: PathBuf,
        #[command(flatten)]
        study: StudyArgs,
        /// Number of draws (overrides montecarlo.runs).
        #[arg(long)]
        runs: Option<usize>,
        /// Seed (overrides montecarlo.seed).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Join the folders of a sharded sweep or Monte Carlo study (`--shard i/N` runs) into one
    /// folder and write its summary, identical to a single-machine run.
    Merge {
        /// Where the merged study goes.
        #[arg(long)]
        out: PathBuf,
        /// The shard folders (each `<OUT>/<name>/sweep` or `<OUT>/<name>/montecarlo`).
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// The metric plotted by a merged sweep.
        #[arg(long, default_value = "rms_last20", value_parser = metric_parser())]
        metric: Metric,
    },
    /// Run one scenario file (TOML; see `examples/`), with the same outputs as `paper`.
    Run {
        /// The scenario file.
        file: PathBuf,
        /// Output folder; the scenario writes into `<OUT>/<name>/`.
        #[arg(long, default_value = "results")]
        out: PathBuf,
    },
}

/// Options shared by the studies.
#[derive(Debug, clap::Args)]
struct StudyArgs {
    /// Output folder.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Skip the runs of this study already recorded in the output folder (after an
    /// interruption). A folder holding another study's records is refused.
    #[arg(long, conflicts_with = "overwrite")]
    resume: bool,
    /// Delete the records, summary and figures already in the output folder (of this or
    /// another study) before running. Without it, a folder holding another study's records
    /// is refused.
    #[arg(long)]
    overwrite: bool,
    /// Run only the slice i/N of the study (indices k with k mod N = i); join the slices
    /// with `deadzone merge`.
    #[arg(long, value_name = "i/N")]
    shard: Option<String>,
    /// Exit with code 4 when more than this share of the runs failed (0 to 1). Every run
    /// failing always exits 4; the default 1 accepts any other number of failures, which a
    /// Monte Carlo study over wide ranges expects.
    #[arg(long, default_value_t = 1.0, value_parser = share_parser)]
    max_failed_share: f64,
}

/// `--max-failed-share`: a number in [0, 1].
fn share_parser(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if (0.0..=1.0).contains(&v) => Ok(v),
        Ok(v) => Err(format!(
            "must be a share from 0 to 1, got {}",
            deadzone::format::number(v)
        )),
        Err(e) => Err(format!("must be a number from 0 to 1, got {s:?} ({e})")),
    }
}

/// `--metric`: one of [`Metric::NAMES`], listed in the help and in the error.
fn metric_parser() -> impl clap::builder::TypedValueParser<Value = Metric> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(Metric::NAMES)
        .map(|name| name.parse::<Metric>().expect("a listed name"))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Lin {
    Auto,
    Hand,
    Engine,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Which {
    Main,
    Paper,
    All,
}

/// What went wrong, as an exit code (see [`EXIT_CODES`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Exit {
    /// 1: nothing below classifies the error.
    Internal = 1,
    /// 2: a scenario, an argument, a verdict or an output folder refused.
    Input = 2,
    /// 3: a file or folder that cannot be read or written.
    Io = 3,
    /// 4: a run diverged or stopped early.
    RunFailed = 4,
}

/// Runs stopped early: the command wrote what they computed and exits with [`Exit::RunFailed`].
#[derive(Debug)]
struct RunsFailed {
    failed: usize,
    total: usize,
    /// "stopped early; their partial trajectories were written", "failed", …
    what: String,
    /// "; the first: <reason>" or "".
    first: String,
}

impl std::fmt::Display for RunsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (n, total, what, first) = (self.failed, self.total, &self.what, &self.first);
        write!(f, "{n} of {total} runs {what}{first}")
    }
}

impl std::error::Error for RunsFailed {}

/// The exit code of an error: the first error of its chain (outermost first) that is one of
/// the library's typed errors decides; an error nothing classifies is internal.
fn classify(e: &anyhow::Error) -> Exit {
    use deadzone::output::OutputError;
    use deadzone::scenario::ScenarioError;
    use deadzone::study::{StudyError, UnknownMetric};
    for cause in e.chain() {
        if cause.is::<RunsFailed>() {
            return Exit::RunFailed;
        }
        if cause.is::<ScenarioError>()
            || cause.is::<UnknownMetric>()
            || cause.is::<deadzone::run::RunError>()
            || cause.is::<deadzone::design::DesignError>()
        {
            return Exit::Input;
        }
        if let Some(o) = cause.downcast_ref::<OutputError>() {
            return match o {
                OutputError::Io { .. } => Exit::Io,
                OutputError::Plot { .. } => Exit::Internal,
            };
        }
        if let Some(s) = cause.downcast_ref::<StudyError>() {
            return match s {
                StudyError::Io { .. } => Exit::Io,
                StudyError::Output(OutputError::Io { .. }) => Exit::Io,
                StudyError::Output(OutputError::Plot { .. }) => Exit::Internal,
                // A definition, a shard argument, or a folder refused.
                _ => Exit::Input,
            };
        }
        if cause.is::<std::io::Error>() {
            return Exit::Io;
        }
    }
    Exit::Internal
}

/// The error and its causes, outermost first, each said once: a cause whose text its
/// wrapper already quotes (`cannot write F: <os error>` over the `<os error>` itself) is
/// left out.
fn message(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let text = cause.to_string();
        // A wrapper may quote its source trimmed (the TOML parser's message ends in a newline).
        if parts
            .last()
            .is_some_and(|prev| prev.contains(text.trim_end()))
        {
            continue;
        }
        parts.push(text);
    }
    parts.join(": ")
}

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", message(&e));
            ExitCode::from(classify(&e) as u8)
        }
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Paper {
            scenario,
            out,
            linearization,
        } => {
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
            }
            run_scenarios(&scenarios, &out)
        }
        Command::Analyze {
            plant,
            along_trajectory,
        } => {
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
        Command::Compare { file, out } => {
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
        Command::Sweep {
            file,
            study,
            metric,
        } => {
            let scenario = load_applicable(&file)?;
            let jobs =
                sweep::plan(&scenario).with_context(|| format!("sweep of {}", file.display()))?;
            let dir = study.out.join(&scenario.name).join("sweep");
            let (folder, records, complete) =
                run_study(&dir, StudyKind::Sweep, &scenario, &jobs, &study)?;
            if complete {
                let files = summary_files(&records, || {
                    sweep::write(folder.dir(), &scenario, &records, metric)
                })?;
                report_study(folder.dir(), files.len(), &records);
                check_failures(&records, study.max_failed_share)?;
            } else {
                check_failures(&records, study.max_failed_share)?;
            }
            Ok(())
        }
        Command::Montecarlo {
            file,
            study,
            runs,
            seed,
        } => {
            let mut scenario = load_applicable(&file)?;
            let Some(mc) = scenario.montecarlo.as_mut() else {
                return Err(deadzone::scenario::ScenarioError::Invalid {
                    field: "montecarlo".into(),
                    reason: "missing: deadzone montecarlo needs a [montecarlo] table".into(),
                })
                .with_context(|| format!("scenario file {}", file.display()));
            };
            if let Some(r) = runs {
                mc.runs = r;
            }
            if let Some(s) = seed {
                mc.seed = s;
            }
            let jobs = montecarlo::plan(&scenario)
                .with_context(|| format!("Monte Carlo study of {}", file.display()))?;
            let dir = study.out.join(&scenario.name).join("montecarlo");
            let (folder, records, complete) =
                run_study(&dir, StudyKind::MonteCarlo, &scenario, &jobs, &study)?;
            if complete {
                let written = summary_files(&records, || {
                    montecarlo::write(folder.dir(), &scenario, &records).map(Some)
                })?;
                let files = written.as_ref().map_or(0, |w| w.files.len());
                report_study(folder.dir(), files, &records);
                // The summary computed here, not read back from the folder.
                if let Some(w) = written {
                    to_stdout(&w.summary);
                }
                check_failures(&records, study.max_failed_share)?;
            } else {
                check_failures(&records, study.max_failed_share)?;
            }
            Ok(())
        }
        Command::Merge {
            out,
            shards,
            metric,
        } => {
            let merged = study::merge(&out, &shards).context("merging shards")?;
            let (scenario, records) = (&merged.scenario, &merged.records);
            let files = summary_files(records, || match merged.folder.kind() {
                StudyKind::MonteCarlo => {
                    montecarlo::write(&out, scenario, records).map(|w| w.files)
                }
                StudyKind::Sweep => sweep::write(&out, scenario, records, metric),
            })?;
            report_study(&out, files.len(), records);
            check_failures(records, 1.0)
        }
        Command::Run { file, out } => {
            let scenario = load_applicable(&file)?;
            run_scenarios(&[scenario], &out)
                .with_context(|| format!("scenario file {}", file.display()))
        }
    }
}

fn progress_bar(total: u64) -> ProgressBar {
    ProgressBar::new(total).with_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}% of {human_len} control steps, eta {eta}",
        )
        .expect("valid template"),
    )
}

/// Runs a study's jobs (this shard's, resuming if asked) in its folder, which stays locked
/// while the returned [`StudyFolder`] lives; returns this shard's records and whether they
/// are the whole study (not sharded), which then gets its summary.
fn run_study(
    dir: &Path,
    kind: StudyKind,
    scenario: &Scenario,
    jobs: &[study::Job],
    args: &StudyArgs,
) -> Result<(StudyFolder, Vec<study::RunRecord>, bool)> {
    let shard = match &args.shard {
        Some(s) => study::Shard::parse(s)?,
        None => study::Shard::ALL,
    };
    let start = if args.resume {
        study::Start::Resume
    } else if args.overwrite {
        study::Start::Overwrite
    } else {
        study::Start::Fresh
    };
    let folder = StudyFolder::open(dir, kind, scenario, start)?;
    if let Some(pid) = folder.took_over() {
        eprintln!(
            "note: took over the lock of {} left by process {pid}, which is gone",
            dir.display()
        );
    }
    let bar = progress_bar(study::total_steps(jobs, shard));
    let records = folder.run_jobs(jobs, shard, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    if shard.count > 1 {
        eprintln!(
            "shard {}/{}: {} runs recorded in {}; join the shards with `deadzone merge`",
            shard.index,
            shard.count,
            records.len(),
            dir.join("runs").display()
        );
        return Ok((folder, records, false));
    }
    Ok((folder, records, true))
}

/// Writes a study's summary with `write`. When every run failed, a figure that cannot be
/// drawn (nothing finite to plot) is noted instead of failing the command, so the failures
/// themselves are what the command reports (see [`check_failures`]).
fn summary_files<T: Default>(
    records: &[study::RunRecord],
    write: impl FnOnce() -> Result<T, deadzone::output::OutputError>,
) -> Result<T> {
    match write() {
        Err(deadzone::output::OutputError::Plot { path, .. })
            if !records.is_empty() && records.iter().all(|r| !r.ok()) =>
        {
            eprintln!(
                "note: the summary figures were not drawn ({} and the rest): every run failed",
                path.display()
            );
            Ok(T::default())
        }
        r => Ok(r?),
    }
}

/// Fails with [`RunsFailed`] (exit 4) when every run failed, or more than `max_share` of
/// them; says how many and the first reason.
fn check_failures(records: &[study::RunRecord], max_share: f64) -> Result<()> {
    let failed: Vec<&study::RunRecord> = records.iter().filter(|r| !r.ok()).collect();
    let total = records.len();
    let all = total > 0 && failed.len() == total;
    if failed.is_empty() || !(all || failed.len() as f64 > max_share * total as f64) {
        return Ok(());
    }
    let first = failed[0];
    Err(RunsFailed {
        failed: failed.len(),
        total,
        what: if all {
            "failed (every run)".into()
        } else {
            format!(
                "failed, more than --max-failed-share = {}",
                deadzone::format::number(max_share)
            )
        },
        first: format!(
            "; the first, run {} ({} {}): {}",
            first.index,
            first.case,
            first.condition,
            first.failure.as_deref().unwrap_or("no reason recorded")
        ),
    }
    .into())
}

fn report_study(dir: &Path, files: usize, records: &[study::RunRecord]) {
    let failed = records.iter().filter(|r| !r.ok()).count();
    if files == 0 {
        eprintln!(
            "{} runs ({failed} failed); the records are in {}",
            records.len(),
            dir.join("runs").display()
        );
        return;
    }
    eprintln!(
        "{} runs ({failed} failed); wrote {files} summary files to {}",
        records.len(),
        dir.display()
    );
}

/// Writes a report to standard output; a reader that went away (`deadzone analyze … | head`)
/// ends the output quietly instead of a panic of `print!`.
fn to_stdout(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    let _ = stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush());
}

fn load(file: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read scenario file {}", file.display()))?;
    Scenario::from_toml(&text).with_context(|| format!("invalid scenario file {}", file.display()))
}

/// Loads a scenario file and checks that the method applies to its plant (the analysis
/// verdict binds; warnings are printed).
fn load_applicable(file: &Path) -> Result<Scenario> {
    let scenario = load(file)?;
    let warnings = scenario
        .check_applicable()
        .with_context(|| format!("scenario file {}", file.display()))?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    Ok(scenario)
}

fn run_scenarios(scenarios: &[Scenario], out: &Path) -> Result<()> {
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
    let bar = progress_bar(total);
    // All runs of all scenarios in one parallel batch, so short and long runs share the cores.
    let all: Vec<_> = specs.iter().flatten().cloned().collect();
    let mut outcomes = execute_all(&all, &|n| bar.inc(n)).context("running the scenarios")?;
    let mut failed = 0;
    let mut tables = String::new();
    for (s, runs) in scenarios.iter().zip(&specs) {
        let rest = outcomes.split_off(runs.len());
        let these = std::mem::replace(&mut outcomes, rest);
        bar.set_message(format!("writing {}", s.name));
        let files = write_scenario(out, s, &these)
            .with_context(|| format!("writing the outputs of scenario {:?}", s.name))?;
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
        bar.suspend(|| {
            eprintln!(
                "wrote {} files to {}",
                files.len(),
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
