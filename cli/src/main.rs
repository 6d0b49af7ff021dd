//! `thermoreg`: the paper's study (`paper`, `reproduce`, `tune`), the master's coupling study
//! (`coupling`) and the co-simulation master (`cosim`). This package only parses arguments and
//! formats and writes results; the studies are in thermoreg-studies, the master in cosim.

mod cosim;
mod coupling;
mod paper;
mod progress;
mod reproduce;
mod tune;

// The figures are in the library (src/lib.rs), where cli/tests/figures.rs checks them.
use thermoreg_cli::{figures, plot};

use clap::{Parser, Subcommand};

/// Bio-inspired spiking temperature regulator (Rosito, Petri, Steur, Heemels): reproduce the
/// paper's study, tune the feedforward gain, and co-simulate FMI 2.0 FMUs wired by SSP files.
#[derive(Debug, Parser)]
#[command(name = "thermoreg", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job: the study of `reproduce`, then the ramp experiment co-simulated through
    /// the FMUs and the master (with and without feedforward), compared with the monolithic
    /// model. Build the FMUs first: `cargo run --release -p fmu-build`.
    Paper(paper::PaperArgs),
    /// Run the paper's study: scenarios `models`, `ubar` and `ramp` (DESIGN.md 4); writes
    /// CSV files, PNG figures and summary.json into --out.
    Reproduce(reproduce::ReproduceArgs),
    /// Measure u~(T) and derive T_set, the slope c and the tuned feedforward gain K = alpha/c.
    Tune(tune::TuneArgs),
    /// Measure the coupling error of the master: the ramp experiment through the FMUs for
    /// several communication steps against the monolithic models (docs/coupling.md).
    Coupling(coupling::CouplingArgs),
    /// Co-simulate an SSP system (SystemStructure.ssd or .ssp) of FMI 2.0 Co-Simulation FMUs.
    Cosim(cosim::CosimArgs),
}

pub type CliResult = Result<(), Box<dyn std::error::Error>>;

fn run(cli: Cli) -> CliResult {
    match cli.command {
        Command::Paper(args) => paper::paper(args),
        Command::Reproduce(args) => reproduce::reproduce(args),
        Command::Tune(args) => tune::run(args),
        Command::Coupling(args) => coupling::run(args),
        Command::Cosim(args) => cosim::run(args),
    }
}

fn main() -> std::process::ExitCode {
    let args = Cli::parse();
    match run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("thermoreg: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
