//! `mvprep`: training shards from recorded episodes. Errors are reported once, here.
//! Exit codes: 0 success, 1 error, 2 usage error, 3 finished but some episodes were skipped.

mod export;
mod report;
mod rerun;
mod shards;

use std::process::ExitCode;

use clap::Parser;

use mvdata_preprocess::cli::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Shards(args) => shards::run(args),
        Command::Export(args) => export::run(args),
        Command::Rerun(args) => rerun::run(args),
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        ExitCode::from(1)
    })
}
