//! `mvprep`: training shards from recorded episodes. Errors are reported once, here.
//! Exit codes: 0 success, 1 error, 2 usage error, 3 finished but some episodes were skipped.

mod cli;
mod export_cmd;
mod report;
mod rerun_cmd;
mod shards_cmd;

use std::process::ExitCode;

use clap::Parser;

use cli::{Cli, Command};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Shards(args) => shards_cmd::run(args),
        Command::Export(args) => export_cmd::run(args),
        Command::Rerun(args) => rerun_cmd::run(args),
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        ExitCode::from(1)
    })
}
