//! The command line: the subcommands and their options (clap).

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use deadzone::study::{Metric, Shard};

use crate::exit::EXIT_CODES;

/// Adaptive fuzzy-logic deadzone compensation of feedback-linearizable plants.
#[derive(Debug, Parser)]
#[command(name = "deadzone", version, about, long_about = None, after_help = EXIT_CODES)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Debug, Subcommand)]
pub(crate) enum Command {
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
        /// Also write every control instant of every run as NumPy files,
        /// `<OUT>/<scenario>/<case>_<condition>/<column>.npy` (as `[output] npy = true`); the
        /// CSV keeps about `[output] csv_rows` rows (10 000) for people. See docs/outputs.md.
        #[arg(long)]
        npy: bool,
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
        /// Print the analysis as JSON (a list of `{"plant", "analysis"}`, every number to the
        /// bit, the verdict as `applies`, `kind`, `reason`) instead of the report.
        #[arg(long)]
        json: bool,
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
    /// `<OUT>/<name>/sweep/summary.csv`, a line plot (one axis) or heat maps (two axes); an
    /// axis over a sensor's resolution is also drawn log-log with the quantization floor
    /// q/sqrt(12) of the channel measuring the output (docs/studies.md).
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
        /// Also write every control instant of every run as NumPy files,
        /// `<OUT>/<scenario>/<case>_<condition>/<column>.npy` (as `[output] npy = true`); the
        /// CSV keeps about `[output] csv_rows` rows (10 000) for people. See docs/outputs.md.
        #[arg(long)]
        npy: bool,
    },
}

/// Options shared by the studies.
#[derive(Debug, clap::Args)]
pub(crate) struct StudyArgs {
    /// Output folder.
    #[arg(long, default_value = "results")]
    pub(crate) out: PathBuf,
    /// Skip the runs of this study already recorded in the output folder (after an
    /// interruption). A folder holding another study's records is refused.
    #[arg(long, conflicts_with = "overwrite")]
    pub(crate) resume: bool,
    /// Delete the records, summary and figures already in the output folder (of this or
    /// another study) before running. Without it, a folder holding another study's records
    /// is refused.
    #[arg(long)]
    pub(crate) overwrite: bool,
    /// Run only the slice i/N of the study (indices k with k mod N = i, 0 <= i < N); join
    /// the slices with `deadzone merge`. `auto` takes i and N from the job array of the
    /// batch system (Slurm SLURM_ARRAY_TASK_*, SGE SGE_TASK_*, LSF LSB_JOBINDEX*, PBS
    /// PBS_ARRAY_INDEX or PBS_ARRAYID), `auto/N` gives N where the environment does not.
    #[arg(long, value_name = "i/N|auto|auto/N", value_parser = shard_parser)]
    pub(crate) shard: Option<Shard>,
    /// Exit with code 4 when more than this share of the runs failed (0 to 1). Every run
    /// failing always exits 4; the default 1 accepts any other number of failures, which a
    /// Monte Carlo study over wide ranges expects.
    #[arg(long, default_value_t = 1.0, value_parser = share_parser)]
    pub(crate) max_failed_share: f64,
}

/// `--shard`: `i/N`, or the job array's task in this process's environment.
fn shard_parser(s: &str) -> Result<Shard, String> {
    Shard::parse(s).map_err(|e| e.to_string())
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
pub(crate) enum Lin {
    Auto,
    Hand,
    Engine,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Which {
    Main,
    Paper,
    All,
}
