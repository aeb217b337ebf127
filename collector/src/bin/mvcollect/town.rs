//! `mvcollect town`: prepare a shared town cache.

use std::process::ExitCode;

use anyhow::Result;

use mvdata_collector::cli::TownArgs;

/// `mvcollect town`: the town's network file, generated into the cache if needed.
pub fn run(args: TownArgs) -> Result<ExitCode> {
    let net = args
        .world
        .net_file_in(&args.world.town_cache_or(std::path::Path::new("data/towns")))?;
    println!("{}", net.display());
    Ok(ExitCode::SUCCESS)
}
