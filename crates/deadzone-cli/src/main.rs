//! `deadzone`: the command-line interface, a thin layer over the `deadzone` library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use deadzone::report::{metrics_table, write_scenario};
use deadzone::run::execute_all;
use deadzone::scenario::Scenario;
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
    },
    /// Can the method be applied to a plant? Relative degree, α and β at the initial state,
    /// det ∂T/∂x and its condition number, singular points over the sampled region
    /// (`[analysis]` in the file), the zero dynamics' eigenvalues, and a verdict.
    Analyze {
        /// A scenario file (its `[model]`, or the arm), or a built-in plant: `flex`,
        /// `flexdamp` or `arm` (both cases).
        plant: String,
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
        Command::Paper { scenario, out } => {
            let scenarios = match scenario {
                Which::Main => vec![Scenario::main()],
                Which::Paper => vec![Scenario::paper()],
                Which::All => vec![Scenario::main(), Scenario::paper()],
            };
            run_scenarios(&scenarios, &out)
        }
        Command::Analyze { plant } => {
            let scenario = match plant.as_str() {
                "flex" | "flexdamp" | "arm" => {
                    let mut s = Scenario::main();
                    s.case.retain(|c| plant == "arm" || c.name() == plant);
                    s
                }
                file => load(Path::new(file))?,
            };
            let reports = scenario
                .analyze()
                .with_context(|| format!("cannot analyse {plant}"))?;
            for (name, a) in reports {
                println!("== {name}\n{a}\n");
            }
            Ok(())
        }
        Command::Run { file, out } => {
            let scenario = load(&file)?;
            run_scenarios(&[scenario], &out)
                .with_context(|| format!("scenario file {}", file.display()))
        }
    }
}

fn load(file: &Path) -> Result<Scenario> {
    let text = std::fs::read_to_string(file)
        .with_context(|| format!("cannot read scenario file {}", file.display()))?;
    Scenario::from_toml(&text).with_context(|| format!("invalid scenario file {}", file.display()))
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
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {human_pos}/{human_len} steps ({per_sec}, eta {eta})",
        )
        .expect("valid template"),
    );
    let mut failed = 0;
    let mut tables = String::new();
    for (s, runs) in scenarios.iter().zip(&specs) {
        let outcomes =
            execute_all(runs, &|n| bar.inc(n)).with_context(|| format!("scenario {:?}", s.name))?;
        bar.set_message(format!("writing {}", s.name));
        let files = write_scenario(out, s, &outcomes)
            .with_context(|| format!("writing the outputs of scenario {:?}", s.name))?;
        failed += outcomes.iter().filter(|o| o.failure.is_some()).count();
        for o in outcomes
            .iter()
            .filter_map(|o| o.failure.as_ref().map(|f| (o, f)))
        {
            bar.suspend(|| eprintln!("warning: {} {}: {}", s.name, o.0.spec.stem(), o.1));
        }
        tables += &metrics_table(&outcomes);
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
