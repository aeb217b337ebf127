//! `mvcollect vehicles`: list a vehicle set, or check a vehicle file.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result};

use mvdata_collector::cli::VehiclesArgs;
use mvdata_collector::vehicles;
use mvdata_schemas::coverage::Span;

pub fn run(args: VehiclesArgs) -> Result<ExitCode> {
    let layout = args.layout.into();
    if let Some(path) = &args.check {
        let ok = vehicles::check_file(path, layout)?;
        return Ok(if ok {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    let profiles = args.vehicle_set.resolve()?;
    let within = match &args.within {
        Some(set) => Some(Span::of(&set.resolve()?, layout)?),
        None => None,
    };
    let mut stdout = std::io::stdout().lock();
    if args.json {
        let listing = vehicles::listing(&args.vehicle_set, &profiles, layout, within.as_ref())?;
        serde_json::to_writer_pretty(&mut stdout, &listing)?;
        writeln!(stdout)?;
    } else if let (Some(span), Some(set)) = (&within, &args.within) {
        vehicles::write_outside(&mut stdout, &profiles, &set.to_string(), span, layout)?;
    } else {
        vehicles::write_table(&mut stdout, &profiles).context("writing the table")?;
    }
    Ok(ExitCode::SUCCESS)
}
