//! `thermoreg`: the paper's study (`reproduce`, `tune`) and the co-simulation master (`cosim`).

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = cli::Cli::parse();
    match cli::run(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("thermoreg: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
