//! `mvcollect render`: one sensor frame of a vehicle as PNG files; prints their paths.

use std::process::ExitCode;

use anyhow::Result;

use mvdata_collector::cli::RenderArgs;

pub fn run(args: RenderArgs) -> Result<ExitCode> {
    for p in mvdata_collector::render::render(&args)? {
        println!("{}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}
