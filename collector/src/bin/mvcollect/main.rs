//! `mvcollect`: the collection command. Errors are reported once, here; each command is in its
//! own module.

mod collection;
mod evaluate;
mod render;
mod town;
mod vehicles;

use std::process::ExitCode;

use clap::Parser;

use mvdata_collector::cli::{Cli, Command};

fn main() -> ExitCode {
    point_proj_at_its_database();
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Vehicles(args)) => vehicles::run(args),
        Some(Command::Evaluate(args)) => evaluate::run(args),
        Some(Command::Plan(args)) => collection::write_plan(args),
        Some(Command::Run(args)) => collection::run_plan(args),
        Some(Command::Merge(args)) => collection::merge_parts(args),
        Some(Command::Worker(args)) => collection::run_worker(args),
        Some(Command::PolicyWorker(args)) => evaluate::policy_worker(args),
        Some(Command::Town(args)) => town::run(args),
        Some(Command::Render(args)) => render::run(args),
        None => collection::collect(cli.collect),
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

/// PROJ, inside libsumo, needs its database for geo-referenced networks (OpenStreetMap
/// imports) and prints `pj_obj_create: Cannot find proj.db` without it: point `PROJ_DATA` at
/// the SUMO wheel's copy unless the user set it. Workers inherit it.
fn point_proj_at_its_database() {
    if std::env::var_os("PROJ_DATA").is_some() {
        return;
    }
    if let Some(dir) = mvdata_traffic::tools::proj_data_dir() {
        #[expect(
            unsafe_code,
            reason = "setting the environment (unsafe since Rust 2024)"
        )]
        // SAFETY: called first thing in `main`, before this process starts any thread, so no
        // other thread can read the environment at the same time.
        unsafe {
            std::env::set_var("PROJ_DATA", dir)
        };
    }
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
