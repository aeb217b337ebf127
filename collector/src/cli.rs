//! Command-line definition of `mvcollect` (clap derive; the doc comments are the help text).

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

use mvdata_schemas::{PhysicsLayout, VehicleSet};

/// Collects multi-vehicle driving data: for every vehicle physics profile of a set, an expert
/// drives that vehicle with its own physics through SUMO traffic, recorded to MCAP.
///
/// Exit codes: 0 success, 1 error, 2 usage error, 3 finished but some episodes failed.
#[derive(Debug, Parser)]
#[command(name = "mvcollect", version, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub collect: CollectArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// List the vehicle profiles of a set, or check a vehicle file.
    Vehicles(VehiclesArgs),
}

/// The vehicle set: catalogue, train, holdout, sampled:N, sampled:N@SEED, or a TOML file.
fn parse_set(s: &str) -> Result<VehicleSet, String> {
    s.parse()
        .map_err(|e: mvdata_schemas::ProfileError| e.to_string())
}

/// Options of the main collection job.
#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Vehicles to collect: catalogue, train, holdout, sampled:N, sampled:N@SEED, or a TOML file.
    #[arg(long, default_value = "catalogue", value_parser = parse_set)]
    pub vehicle_set: VehicleSet,
}

/// The physics vector layout (how many torque points and gears it holds).
#[derive(Debug, Args, Clone, Copy)]
pub struct LayoutArgs {
    /// Torque-curve points in the physics vector.
    #[arg(long, default_value_t = PhysicsLayout::default().torque_points)]
    pub torque_points: usize,
    /// Forward gears in the physics vector.
    #[arg(long, default_value_t = PhysicsLayout::default().gears)]
    pub gears: usize,
}

impl From<LayoutArgs> for PhysicsLayout {
    fn from(a: LayoutArgs) -> Self {
        PhysicsLayout {
            torque_points: a.torque_points,
            gears: a.gears,
        }
    }
}

/// Options of `mvcollect vehicles`.
#[derive(Debug, Args)]
pub struct VehiclesArgs {
    /// The set to list.
    #[arg(long, default_value = "catalogue", value_parser = parse_set, conflicts_with = "check")]
    pub vehicle_set: VehicleSet,
    /// Print JSON on stdout: each profile, its raw physics vector, mask and dimension names.
    #[arg(long)]
    pub json: bool,
    /// Validate a vehicle TOML file and report every error; exits 1 when it has any.
    #[arg(long, value_name = "FILE")]
    pub check: Option<PathBuf>,
    #[command(flatten)]
    pub layout: LayoutArgs,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_main_job_and_subcommands() {
        let cli = Cli::try_parse_from(["mvcollect"]).unwrap();
        assert!(cli.command.is_none());
        assert_eq!(cli.collect.vehicle_set, VehicleSet::Catalogue);

        let cli = Cli::try_parse_from(["mvcollect", "--vehicle-set", "sampled:4@9"]).unwrap();
        assert_eq!(
            cli.collect.vehicle_set,
            VehicleSet::Sampled { count: 4, seed: 9 }
        );

        let cli = Cli::try_parse_from([
            "mvcollect",
            "vehicles",
            "--vehicle-set",
            "holdout",
            "--json",
        ])
        .unwrap();
        match cli.command {
            Some(Command::Vehicles(v)) => {
                assert_eq!(v.vehicle_set, VehicleSet::Holdout);
                assert!(v.json);
                assert_eq!(PhysicsLayout::from(v.layout), PhysicsLayout::default());
            }
            other => panic!("{other:?}"),
        }
        let cli = Cli::try_parse_from([
            "mvcollect",
            "vehicles",
            "--check",
            "cars.toml",
            "--gears",
            "12",
        ])
        .unwrap();
        match cli.command {
            Some(Command::Vehicles(v)) => {
                assert_eq!(v.check, Some(PathBuf::from("cars.toml")));
                assert_eq!(v.layout.gears, 12);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn rejects_bad_sets_with_the_value() {
        let err = Cli::try_parse_from(["mvcollect", "--vehicle-set", "trucks"]).unwrap_err();
        assert!(
            err.to_string().contains("unknown vehicle set `trucks`"),
            "{err}"
        );
        assert_eq!(err.exit_code(), 2);
    }
}
