//! The `brittle` command line.

mod bench;
mod info;
mod run;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::error::Error;

/// Dynamic fracture of impact-loaded brittle solids on a triangular bond lattice.
#[derive(Parser, Debug)]
#[command(name = "brittle", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one simulation (the MODEL.md reference case by default) and write its outputs.
    Run(run::RunArgs),
    /// Measure engine throughput (particle-steps per second) on the reference case.
    Bench(bench::BenchArgs),
    /// List GPU adapters with their backend, device type and the limits the GPU engine uses.
    Info,
}

/// Parses the command line, runs the command and maps errors to exit codes
/// (2 for bad input, 1 for failures).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Bench(a) => bench::bench(a),
        Command::Info => info::info(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// Reads a config file, naming it in the error.
fn read_config(path: Option<&std::path::Path>) -> Result<Option<String>, Error> {
    path.map(|p| std::fs::read_to_string(p).map_err(|e| Error::config("--config", format!("cannot read {}: {e}", p.display()))))
        .transpose()
}
