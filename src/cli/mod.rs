//! The `brittle` command line.

mod bench;
mod grains;
mod info;
mod pictures;
mod run;
mod study;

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
    /// Run a study (seeded ensembles over conditions); resumable and shardable.
    Study(study::StudyArgs),
    /// Combine the shard directories of one study into the outputs of the whole study.
    Merge(study::MergeArgs),
    /// Run the source study of MODEL.md section 7 and write its figures and report.md.
    Paper(study::PaperArgs),
    /// Generate the grain map a run config describes and write grains.png, grains_map.png,
    /// grains.csv and grains.json.
    Grains(grains::GrainsArgs),
    /// List GPU adapters with their backend, device type and the limits the GPU engine uses.
    Info,
}

/// Parses the command line, runs the command and maps errors to exit codes
/// (2 for bad input, 1 for failures).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    crate::engine::gpu::quiet_mesa();
    let result = match cli.command {
        Command::Run(a) => run::run(a),
        Command::Bench(a) => bench::bench(a),
        Command::Study(a) => study::study(a),
        Command::Merge(a) => study::merge_cmd(a),
        Command::Paper(a) => study::paper(a),
        Command::Grains(a) => grains::grains(a),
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

/// Says so when `--adapter` is given beside `--engine cpu`, which has no adapter to pick
/// (a script may pass the same options to both engines, so it is a notice, not an error).
fn note_unused_adapter(cpu: bool, adapter: Option<&str>) {
    if let (true, Some(a)) = (cpu, adapter) {
        eprintln!(
            "note: --adapter \"{a}\" picks a GPU adapter; the CPU engine runs here and ignores it (add --engine gpu to use it)"
        );
    }
}

/// Reads a config file, naming it in the error.
fn read_config(path: Option<&std::path::Path>) -> Result<Option<String>, Error> {
    path.map(|p| {
        std::fs::read_to_string(p)
            .map_err(|e| Error::config("--config", format!("cannot read {}: {e}", p.display())))
    })
    .transpose()
}
