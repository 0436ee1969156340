//! `deadzone`: the command-line interface, a thin layer over the `deadzone` library.

mod cli;
mod commands;
mod exit;

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;

use cli::{Cli, Command};
use exit::{classify, message};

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
            npy,
        } => commands::paper::paper(scenario, out, linearization, npy),
        Command::Analyze {
            plant,
            along_trajectory,
            json,
        } => commands::analyze::analyze(plant, along_trajectory, json),
        Command::Compare { file, out } => commands::compare::compare(file, out),
        Command::Sweep {
            file,
            study,
            metric,
        } => commands::sweep::sweep(file, study, metric),
        Command::Montecarlo {
            file,
            study,
            runs,
            seed,
        } => commands::montecarlo::montecarlo(file, study, runs, seed),
        Command::Merge {
            out,
            shards,
            metric,
        } => commands::merge::merge(out, shards, metric),
        Command::Run { file, out, npy } => commands::run::run(file, out, npy),
    }
}
