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
    /// Co-simulate an SSP system (SystemStructure.ssd or .ssp) of FMI 2.0 Co-Simulation FMUs,
    /// or run a single FMI 2.0 Co-Simulation FMU (.fmu) as fmusim and fmpy do.
    Cosim(cosim::CosimArgs),
}

pub type CliResult = Result<(), Box<dyn std::error::Error>>;

/// A run ended by SIGINT or SIGTERM after writing what it had: the message says where
/// ("interrupted at t = ..., N rows in FILE"); the status is 130, as shells report a command
/// ended by Ctrl-C.
#[derive(Debug)]
pub struct Interrupted(pub String);

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// Every error of the program and of clap starts with this.
const ERROR_PREFIX: &str = "thermoreg: error:";

fn run(cli: Cli) -> CliResult {
    match cli.command {
        Command::Paper(args) => paper::paper(args),
        Command::Reproduce(args) => reproduce::reproduce(args),
        Command::Tune(args) => tune::run(args),
        Command::Coupling(args) => coupling::run(args),
        Command::Cosim(args) => cosim::run(args),
    }
}

/// Whether `error` is a write to a closed pipe (`thermoreg cosim ... | head`): then the
/// reader has all it wants, and the program ends quietly with status 0, as Unix tools do.
fn is_closed_pipe(error: &(dyn std::error::Error + 'static)) -> bool {
    let mut source = Some(error);
    while let Some(e) = source {
        let io = e
            .downcast_ref::<std::io::Error>()
            .or(match e.downcast_ref() {
                Some(::cosim::RunError::Output { error, .. }) => Some(error),
                _ => None,
            });
        if io.is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe) {
            return true;
        }
        source = e.source();
    }
    false
}

fn main() -> std::process::ExitCode {
    let args = match Cli::try_parse() {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version: standard output, status 0
        Err(e) => {
            // clap's message starts with "error:"; one prefix for all errors.
            let text = e.render().to_string();
            let text = text.strip_prefix("error:").unwrap_or(&text);
            eprint!("{ERROR_PREFIX}{text}");
            return std::process::ExitCode::from(2);
        }
    };
    match run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) if is_closed_pipe(e.as_ref()) => std::process::ExitCode::SUCCESS,
        Err(e) => match e.downcast_ref::<Interrupted>() {
            Some(interrupted) => {
                eprintln!("thermoreg: {interrupted}");
                std::process::ExitCode::from(130)
            }
            None => {
                eprintln!("{ERROR_PREFIX} {e:#}");
                std::process::ExitCode::FAILURE
            }
        },
    }
}
