//! Command line of `thermoreg`. Each subcommand lives in its own module.

pub mod cosim;
pub mod plot;

use clap::{Parser, Subcommand};

/// Bio-inspired spiking temperature regulator (Rosito, Petri, Steur, Heemels): reproduce the
/// paper's study, tune the feedforward gain, and co-simulate FMI 2.0 FMUs wired by SSP files.
#[derive(Debug, Parser)]
#[command(name = "thermoreg", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Co-simulate an SSP system (SystemStructure.ssd or .ssp) of FMI 2.0 Co-Simulation FMUs.
    Cosim(cosim::CosimArgs),
}

pub type CliResult = Result<(), Box<dyn std::error::Error>>;

pub fn run(cli: Cli) -> CliResult {
    match cli.command {
        Command::Cosim(args) => cosim::run(args),
    }
}
