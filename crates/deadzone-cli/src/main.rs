//! `deadzone`: the command-line interface, a thin layer over the `deadzone` library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use deadzone::report::{metrics_table, write_scenario};
use deadzone::run::execute_all;
use deadzone::scenario::{LinearizationKind, Scenario};
use deadzone::study::{self, compare, montecarlo, sweep, Metric, StudyFolder, StudyKind};
use indicatif::{ProgressBar, ProgressStyle};

/// Adaptive fuzzy-logic deadzone compensation of feedback-linearizable plants.
#[derive(Debug, Parser)]
#[command(version, about, long_about = None)]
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
        /// Which built-in scenario of SCENARIO.md: `main` (18 s period, 72 s), `paper`
        /// (the paper's literal 1800 s sine, 1.8 M steps a run) or `all`.
        #[arg(long, value_enum, default_value_t = Which::Main)]
        scenario: Which,
        /// Output folder; each scenario writes into `<OUT>/<scenario>/`.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// How T(x), alpha and beta are computed: the hand-coded forms of ERRATA part B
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

fn main() -> ExitCode {
    match real_main() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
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
                println!("== {name}\n{a}\n");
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
            print!("{}", compare::table(&runs));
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
            let (folder, records) = run_study(&dir, StudyKind::Sweep, &scenario, &jobs, &study)?;
            if let Some(records) = records {
                let files = sweep::write(folder.dir(), &scenario, &records, metric)?;
                report_study(folder.dir(), files.len(), &records);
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
            let mc = scenario
                .montecarlo
                .as_mut()
                .with_context(|| format!("{} has no [montecarlo] table", file.display()))?;
            if let Some(r) = runs {
                mc.runs = r;
            }
            if let Some(s) = seed {
                mc.seed = s;
            }
            let jobs = montecarlo::plan(&scenario)
                .with_context(|| format!("Monte Carlo study of {}", file.display()))?;
            let dir = study.out.join(&scenario.name).join("montecarlo");
            let (folder, records) =
                run_study(&dir, StudyKind::MonteCarlo, &scenario, &jobs, &study)?;
            if let Some(records) = records {
                let written = montecarlo::write(folder.dir(), &scenario, &records)?;
                report_study(folder.dir(), written.files.len(), &records);
                // The summary computed here, not read back from the folder.
                print!("{}", written.summary);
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
            let files = match merged.folder.kind() {
                StudyKind::MonteCarlo => montecarlo::write(&out, scenario, records)?.files,
                StudyKind::Sweep => sweep::write(&out, scenario, records, metric)?,
            };
            report_study(&out, files.len(), records);
            Ok(())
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
/// while the returned [`StudyFolder`] lives; returns the records when the study is complete
/// here (not sharded), for its summary.
fn run_study(
    dir: &Path,
    kind: StudyKind,
    scenario: &Scenario,
    jobs: &[study::Job],
    args: &StudyArgs,
) -> Result<(StudyFolder, Option<Vec<study::RunRecord>>)> {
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
        return Ok((folder, None));
    }
    Ok((folder, Some(records)))
}

fn report_study(dir: &Path, files: usize, records: &[study::RunRecord]) {
    let failed = records.iter().filter(|r| !r.ok()).count();
    eprintln!(
        "{} runs ({failed} failed); wrote {files} summary files to {}",
        records.len(),
        dir.display()
    );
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
    let total: u64 = specs.iter().flatten().map(|r| r.steps as u64 + 1).sum();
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
        tables += &metrics_table(&these);
        // The main scenario, however it is linearized, is checked against SCENARIO.md.
        let mut plain = s.clone();
        plain.design.linearization = LinearizationKind::Auto;
        if plain == Scenario::main() {
            let bad = deadzone::acceptance::mismatches(&these);
            tables += &if bad.is_empty() {
                "\nmain: every row matches SCENARIO.md's acceptance table to the digits it gives.\n"
                    .to_string()
            } else {
                format!(
                    "\nmain: differs from SCENARIO.md's acceptance table:\n  {}\n",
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
    print!("{tables}");
    if failed > 0 {
        bail!("{failed} run(s) stopped early; their partial trajectories were written");
    }
    Ok(())
}
