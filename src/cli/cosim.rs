//! `thermoreg cosim`: the co-simulation master's command line (being written).

use clap::Args;

#[derive(Debug, Args)]
pub struct CosimArgs {
    /// The system: a SystemStructure.ssd file or an .ssp archive.
    pub system: std::path::PathBuf,
}

pub fn run(args: CosimArgs) -> super::CliResult {
    Err(format!("cosim {}: not implemented yet", args.system.display()).into())
}
