//! `mvcollect`: the collection command. Errors are reported once, here.

use std::io::Write;
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Parser;

use mvdata_collector::cli::{Cli, CollectArgs, Command, EvaluateArgs, VehiclesArgs};
use mvdata_collector::{evaluate_cmd, render_cmd, vehicles_cmd};

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Vehicles(args)) => vehicles(args),
        Some(Command::Evaluate(args)) => evaluate(args),
        Some(Command::Render(args)) => render_cmd::render(&args).map(|paths| {
            for p in paths {
                println!("{}", p.display());
            }
            ExitCode::SUCCESS
        }),
        None => collect(cli.collect),
    };
    match result {
        Ok(code) => code,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

fn vehicles(args: VehiclesArgs) -> Result<ExitCode> {
    let layout = args.layout.into();
    if let Some(path) = &args.check {
        let ok = vehicles_cmd::check_file(path, layout)?;
        return Ok(if ok {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    let profiles = args.vehicle_set.resolve()?;
    let mut stdout = std::io::stdout().lock();
    if args.json {
        let listing = vehicles_cmd::listing(&args.vehicle_set, &profiles, layout)?;
        serde_json::to_writer_pretty(&mut stdout, &listing)?;
        writeln!(stdout)?;
    } else {
        vehicles_cmd::write_table(&mut stdout, &profiles).context("writing the table")?;
    }
    Ok(ExitCode::SUCCESS)
}

fn evaluate(args: EvaluateArgs) -> Result<ExitCode> {
    let profiles = args.vehicle_set.resolve()?;
    let net = args.world.net_file()?;
    let mut results = Vec::new();
    let total = profiles.len() * args.world.routes;
    for profile in &profiles {
        for route in 0..args.world.routes {
            let summary = evaluate_cmd::evaluate_one(profile, &args.world, &net, route)?;
            eprintln!(
                "[{}/{total}] {} route {route}: {:?}, DS {:.1}",
                results.len() + 1,
                profile.id,
                summary.end,
                summary.scores.driving_score
            );
            results.push(summary);
        }
    }
    let mut stdout = std::io::stdout().lock();
    if args.json {
        serde_json::to_writer_pretty(&mut stdout, &results)?;
        writeln!(stdout)?;
    } else {
        evaluate_cmd::write_table(&mut stdout, &results)?;
    }
    Ok(ExitCode::SUCCESS)
}

fn collect(args: CollectArgs) -> Result<ExitCode> {
    let profiles = args
        .vehicle_set
        .resolve()
        .with_context(|| format!("resolving --vehicle-set {}", args.vehicle_set))?;
    eprintln!(
        "vehicle set {}: {} vehicle(s) resolved.",
        args.vehicle_set,
        profiles.len()
    );
    vehicles_cmd::write_table(&mut std::io::stderr().lock(), &profiles)?;
    eprintln!(
        "Episode collection (dynamics, expert, sensors, MCAP recording) is not built yet; \
         see docs/ARCHITECTURE.md for what exists. Nothing was written."
    );
    Ok(ExitCode::SUCCESS)
}

/// A closed stdout (`mvcollect vehicles | head`) is not an error worth reporting.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        let kind = cause
            .downcast_ref::<std::io::Error>()
            .map(std::io::Error::kind)
            .or_else(|| {
                cause
                    .downcast_ref::<serde_json::Error>()
                    .and_then(serde_json::Error::io_error_kind)
            });
        kind == Some(std::io::ErrorKind::BrokenPipe)
    })
}
