//! `mvprep export`: episodes in another trainer's on-disk layout.

use std::process::ExitCode;

use anyhow::Result;

use crate::report::finish;
use mvdata_preprocess::cli::{ExportArgs, ExportFormat};

pub fn run(a: ExportArgs) -> Result<ExitCode> {
    use mvdata_preprocess::transfuser::{self, ExportConfig};
    let ExportFormat::Transfuser = a.format;
    let c = a.common;
    let report = transfuser::run(&ExportConfig {
        filter: c.filter(),
        jobs: c.jobs(),
        inputs: c.inputs,
        out: c.out,
        strict: c.strict,
    })?;
    let frames: usize = report.routes.iter().map(|r| r.frames).sum();
    let counts = format!("{} route folder(s), {frames} frames", report.routes.len());
    finish(c.json, &report, &report.out, &report.skipped, &counts)
}
