//! `thermoreg coupling`: the coupling-error study (being written).

use clap::Args;

#[derive(Debug, Args)]
pub struct CouplingArgs {
    /// Directory for the tables.
    #[arg(long, value_name = "DIR")]
    pub out: std::path::PathBuf,
}

pub fn run(args: CouplingArgs) -> super::CliResult {
    Err(format!("coupling {}: not implemented yet", args.out.display()).into())
}
