//! What every command prints when it is done, and its exit code.

use std::process::ExitCode;

use anyhow::Result;

use mvdata_preprocess::batch::Skipped;

/// Prints what a command wrote (`--json`: the whole report on stdout; otherwise its output
/// directory) and the skipped episodes; exit code 3 when any was skipped.
pub fn finish(
    json: bool,
    report: &impl serde::Serialize,
    out: &std::path::Path,
    skipped: &[Skipped],
    counts: &str,
) -> Result<ExitCode> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{}", out.display());
    }
    for s in skipped {
        eprintln!("skipped: {}", s.error);
    }
    eprintln!("{counts}; {} episode(s) skipped", skipped.len());
    Ok(if skipped.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(3)
    })
}
