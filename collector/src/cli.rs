//! Command-line definition of `mvcollect` (clap derive; the doc comments are the help text).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};

use mvdata_schemas::VehicleSet;
pub use mvdata_schemas::layout_args::LayoutArgs;
use mvdata_sim::infractions::EpisodeLimits;
use mvdata_traffic::{Town, TownSpec};

use crate::collect::plan::PlanSpec;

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
    /// Drive every vehicle of a set with the expert (no sensors, nothing recorded), or with a
    /// learned policy (`--policy`) through TransFuser++'s fixed waypoint controller, and print
    /// a per-vehicle table of route completion, infraction penalty, driving score and
    /// infractions (docs/evaluation.md).
    Evaluate(EvaluateArgs),
    /// Write the deterministic list of episodes (one JSON job per line) for `mvcollect run`.
    Plan(PlanArgs),
    /// Run a plan, or one shard of it (for clusters: each machine runs --shard I/N).
    Run(RunArgs),
    /// Merge the parts of one plan (the outputs of `run --shard I/N`) into one collection: every
    /// part's run record, manifest and episode SHA-256 are checked, then OUT gets one manifest
    /// in plan order (the episodes stay in their parts, or are moved with --move).
    Merge(MergeArgs),
    /// Record one episode (internal: used by the scheduler).
    #[command(hide = true)]
    Worker(WorkerArgs),
    /// Run policy episodes given on stdin with one policy process (internal: used by
    /// `evaluate --policy`).
    #[command(hide = true)]
    PolicyWorker(PolicyWorkerArgs),
    /// Generate the town of these options into the town cache (or find it there) and print the
    /// path of its network file: for preparing a shared cache before a cluster run.
    Town(TownArgs),
    /// Drive a vehicle with the expert for a while and write what its sensors see at that
    /// moment as PNG files: camera RGB, semantics and depth, and the LiDAR BEV grid.
    Render(RenderArgs),
}

/// Options of `mvcollect render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The vehicle (an id from the catalogue).
    #[arg(long, default_value = "vehicle.lincoln.mkz_2017")]
    pub vehicle: String,
    /// Sim time after which the frame is taken, s.
    #[arg(long, default_value_t = 25.0)]
    pub after_s: f64,
    /// Directory for rgb.png, semantic.png, depth.png and bev.png.
    #[arg(long, default_value = "render")]
    pub out: PathBuf,
    #[command(flatten)]
    pub world: WorldArgs,
}

/// Options of `mvcollect town`.
#[derive(Debug, Args)]
pub struct TownArgs {
    #[command(flatten)]
    pub world: WorldArgs,
}

/// Which town to drive in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TownKind {
    Grid,
    Spider,
    Random,
}

/// Town, traffic and route options shared by the commands that drive.
#[derive(Debug, Clone, Args)]
pub struct WorldArgs {
    /// Generated town kind (ignored with --net).
    #[arg(long, value_enum, default_value_t = TownKind::Grid)]
    pub town: TownKind,
    /// Junctions per side (grid), arms (spider) or growth iterations (random).
    #[arg(long, default_value_t = 4)]
    pub town_size: u32,
    /// Lanes per direction of generated towns.
    #[arg(long, default_value_t = 2)]
    pub lanes: u32,
    /// A SUMO network to drive in instead of a generated town.
    #[arg(long, value_name = "FILE")]
    pub net: Option<PathBuf>,
    /// Where generated towns are cached (default: OUT/towns when collecting, else
    /// data/towns for `town`, the system's temporary directory for `evaluate` and `render`).
    /// Safe to share between runs, processes and machines: one generator per town at a time.
    #[arg(long, value_name = "DIR")]
    pub town_cache: Option<PathBuf>,
    /// Ego routes per vehicle.
    #[arg(long, default_value_t = 1)]
    pub routes: usize,
    /// Length of each ego route, m.
    #[arg(long, default_value_t = 200.0)]
    pub route_length_m: f64,
    /// Background vehicles in the town.
    #[arg(long, default_value_t = 80)]
    pub traffic: usize,
    /// Pedestrians on the town's sidewalks (a network without sidewalks has none).
    #[arg(long, default_value_t = 60)]
    pub pedestrians: usize,
    /// At most this many background vehicles per km of lane cars may drive, and pedestrians
    /// per km of sidewalk: a small network takes fewer than --traffic and --pedestrians (with
    /// 80 vehicles on SUMO's 2.6 km of Ingolstadt lanes its traffic locks itself; the default
    /// generated town has 6 per km). 0: no cap (docs/traffic.md).
    #[arg(long, default_value_t = mvdata_traffic::DEFAULT_MAX_PER_KM)]
    pub max_per_km: f64,
    /// Keep the background vehicles and pedestrians within this radius of the ego, as many as
    /// --traffic and --pedestrians put there town-wide: those that fall farther away are
    /// removed, and new ones start 100 m or more away, beyond what the sensors read. SUMO then
    /// simulates a fraction of the town (docs/performance.md). 150 keeps the density the ego
    /// sees in generated grid towns; on real nets it changes it (docs/traffic.md). 0: over the
    /// whole town.
    #[arg(long, default_value_t = 0.0, value_parser = traffic_radius)]
    pub traffic_radius_m: f64,
    /// Scenario events per minute of driving (a leader braking hard, a cut-in, a red-light
    /// runner, a pedestrian stepping out; seeded, recorded on /scenario/events); 0: none.
    #[arg(long, default_value_t = 2.0)]
    pub scenario_rate: f64,
    /// Base seed: route i of every vehicle uses seed + i (the same routes and traffic for all).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Each vehicle drives routes of its own: route i of the k-th vehicle uses
    /// seed + k x routes + i (training data: as many places as episodes), instead of every
    /// vehicle the same routes (comparisons between vehicles).
    #[arg(long)]
    pub distinct_routes: bool,
    /// Standing still longer than this ends an episode as blocked, s.
    #[arg(long, default_value_t = 180.0)]
    pub blocked_after_s: f64,
}

/// Options of `mvcollect evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    #[arg(long, default_value = "catalogue")]
    pub vehicle_set: VehicleSet,
    #[command(flatten)]
    pub world: WorldArgs,
    /// Print the per-episode results as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Print the physics signature instead: per vehicle, launch acceleration, braking
    /// deceleration, cornering speed and trip time next to what its profile predicts, and the
    /// rank correlation of each across vehicles (docs/dynamics.md).
    #[arg(long, conflicts_with = "policy")]
    pub signature: bool,
    /// With `--signature`: also draw it as PNG plots in this directory (speed over time on
    /// route 0 per vehicle; launch and braking against capability).
    #[arg(long, value_name = "DIR", requires = "signature")]
    pub plot: Option<std::path::PathBuf>,
    #[command(flatten)]
    pub policy: PolicyArgs,
}

/// Options of a learned policy's evaluation (`evaluate --policy`).
#[derive(Debug, Clone, Args)]
pub struct PolicyArgs {
    /// The policy: a command run with `sh -c` that speaks the policy protocol on its stdin and
    /// stdout (docs/evaluation.md), e.g. 'python3 python/examples/route_policy.py'.
    #[arg(long, value_name = "COMMAND")]
    pub policy: Option<String>,
    /// A shard dataset (`mvprep shards` output): the physics layout and normalisation bounds
    /// come from its index.json, so the policy sees what it was trained on. Default: the
    /// default layout, bounds over the catalogue's train vehicles.
    #[arg(long, value_name = "DIR", requires = "policy")]
    pub shards: Option<PathBuf>,
    /// How often the policy is asked, Hz (a divisor of the 20 Hz simulation; the CARLA
    /// leaderboard's agents run at 20).
    #[arg(long, default_value_t = 20, value_parser = parse_policy_hz)]
    pub policy_hz: u32,
    /// Longest wait for one answer of the policy before its episode fails, s.
    #[arg(long, default_value_t = 10.0)]
    pub policy_timeout_s: f64,
    /// Longest wait for the policy's hello after it is started (a model loads first), s.
    #[arg(long, default_value_t = 120.0)]
    pub policy_startup_timeout_s: f64,
    /// Record every episode under DIR as collection does (episodes/*.mcap and manifest.jsonl),
    /// with the policy's answers on /policy/action.
    #[arg(long, value_name = "DIR", requires = "policy")]
    pub record: Option<PathBuf>,
    /// Do not record TransFuser++'s augmented camera with --record.
    #[arg(long, requires = "record")]
    pub no_augmented_camera: bool,
    /// Evaluation workers, each with its own policy process (default: 1).
    #[arg(long, requires = "policy")]
    pub jobs: Option<usize>,
    /// Never restart a vehicle that has stood for 55 s (TransFuser++'s agent creeps forward
    /// then, unless its LiDAR sees something just ahead: docs/evaluation.md).
    #[arg(long, requires = "policy")]
    pub no_creep: bool,
}

/// A `--policy-hz` that is not a divisor of the simulation's rate.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PolicyHzError {
    #[error("{0:?} is not a whole number of Hz")]
    NotANumber(String),
    #[error("{0} Hz does not divide the 20 Hz simulation (1, 2, 4, 5, 10 or 20)")]
    NotADivisor(u32),
}

/// `--policy-hz`: a divisor of 20.
fn parse_policy_hz(s: &str) -> Result<u32, PolicyHzError> {
    let hz: u32 = s
        .parse()
        .map_err(|_| PolicyHzError::NotANumber(s.to_owned()))?;
    if hz == 0 || 20 % hz != 0 {
        return Err(PolicyHzError::NotADivisor(hz));
    }
    Ok(hz)
}

/// `--traffic-radius-m`: 0 or at least [`mvdata_traffic::around::MIN_RADIUS_M`].
fn traffic_radius(s: &str) -> Result<f64, String> {
    let radius_m: f64 = s
        .parse()
        .map_err(|_| format!("{s:?} is not a number of metres"))?;
    mvdata_traffic::around::check_radius(radius_m).map_err(|e| e.to_string())
}

/// Options of the internal `mvcollect policy-worker`.
#[derive(Debug, Args)]
pub struct PolicyWorkerArgs {
    /// Threads for the camera and the LiDAR.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: u32,
    /// Prefix of the policy's stderr lines.
    #[arg(long, default_value = "policy")]
    pub label: String,
}

/// Options of the main collection job.
#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Vehicles to collect: catalogue, train, holdout, sampled:N, sampled:N@SEED, ids:ID,ID (catalogue vehicles by id), or a TOML file.
    #[arg(long, default_value = "catalogue")]
    pub vehicle_set: VehicleSet,
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub sensors: SensorArgs,
    #[command(flatten)]
    pub run: RunFlags,
}

/// What is recorded besides the TransFuser++ rig's front camera and LiDAR.
#[derive(Debug, Clone, Copy, Args)]
pub struct SensorArgs {
    /// Do not record TransFuser++'s augmented camera (the front camera shifted and turned per
    /// frame, which its loader trains on half of the time): about 1.4 times faster. Exports
    /// then use the front camera in its place, unshifted.
    #[arg(long)]
    pub no_augmented_camera: bool,
    /// Record the cameras' RGB with the episode's exposure (0.75-1.25) and sensor noise (up to
    /// 6 levels), drawn from its seed: an augmentation. Depth and semantics are unchanged.
    #[arg(long)]
    pub camera_noise: bool,
    /// Record no camera (RGB, depth, semantics): for models that read none (the privileged
    /// planners, LiDAR-only models); about twice as fast. Shard samples then have no
    /// `rgb_jpeg`, and the TransFuser++ export refuses such episodes.
    #[arg(long, conflicts_with = "camera_noise")]
    pub no_camera: bool,
}

/// How a collection runs and where it writes.
#[derive(Debug, Clone, Args)]
pub struct RunFlags {
    /// Output directory: episodes/, manifest.jsonl, logs/, towns/.
    #[arg(long, default_value = "data")]
    pub out: PathBuf,
    /// Worker processes (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Threads each worker renders and casts rays on (default: the cores shared out among
    /// the workers, at least 1). The recorded bytes are the same for any number.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub threads_per_worker: Option<u32>,
    /// Continue an interrupted run in --out: finished episodes (present, hash matching) are
    /// kept, the rest recorded.
    #[arg(long)]
    pub resume: bool,
    /// Extra attempts for an episode whose worker failed or crashed.
    #[arg(long, default_value_t = 2)]
    pub retries: u32,
    /// Print the per-episode results as JSON on stdout instead of the per-vehicle table.
    #[arg(long)]
    pub json: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// Also write the run's figures (frames, simulation steps, wall-clock, per-stage seconds,
    /// SUMO's own step among them) as JSON to FILE.
    #[arg(long, value_name = "FILE")]
    pub report: Option<PathBuf>,
}

/// Options of `mvcollect plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    #[arg(long, default_value = "catalogue")]
    pub vehicle_set: VehicleSet,
    #[command(flatten)]
    pub world: WorldArgs,
    #[command(flatten)]
    pub sensors: SensorArgs,
}

/// Options of `mvcollect run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// A plan written by `mvcollect plan` (one JSON job per line).
    #[arg(long, value_name = "FILE")]
    pub plan: PathBuf,
    /// Run only part I of N (0-based): jobs whose line number modulo N is I.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<crate::collect::plan::Shard>,
    /// Where the plan's generated towns are cached (default: OUT/towns).
    #[arg(long, value_name = "DIR")]
    pub town_cache: Option<PathBuf>,
    #[command(flatten)]
    pub run: RunFlags,
}

/// Options of `mvcollect merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The parts: output directories of `mvcollect run --shard I/N` of one plan, all N of them.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The merged collection's directory (its manifest.jsonl, run.json and, with --move,
    /// episodes/).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Move the episode files into OUT/episodes (one file system) instead of pointing at them
    /// in their parts.
    #[arg(long = "move")]
    pub move_files: bool,
    /// The merged manifest's entries as JSON instead of the per-vehicle table.
    #[arg(long)]
    pub json: bool,
}

/// Options of the internal `mvcollect worker` (one episode; job on stdin, result on stdout).
#[derive(Debug, Args)]
pub struct WorkerArgs {
    #[arg(long)]
    pub out: PathBuf,
    /// Where generated towns are cached.
    #[arg(long)]
    pub town_cache: PathBuf,
    /// Threads for the camera and the LiDAR.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: u32,
}

/// Options of `mvcollect vehicles`.
#[derive(Debug, Args)]
pub struct VehiclesArgs {
    /// The set to list.
    #[arg(long, default_value = "catalogue", conflicts_with = "check")]
    pub vehicle_set: VehicleSet,
    /// Print JSON on stdout: each profile, its raw physics vector, mask and dimension names.
    #[arg(long)]
    pub json: bool,
    /// Validate a vehicle TOML file and report every error; exits 1 when it has any.
    #[arg(long, value_name = "FILE")]
    pub check: Option<PathBuf>,
    /// List, per vehicle, the physics dimensions outside the range this set spans (what a model
    /// trained on it would extrapolate to); with --json, as each vehicle's `outside`.
    #[arg(long, value_name = "SET", conflicts_with = "check")]
    pub within: Option<VehicleSet>,
    #[command(flatten)]
    pub layout: LayoutArgs,
}

impl WorldArgs {
    /// The town these options name.
    pub fn town(&self) -> Town {
        match (&self.net, self.town) {
            (Some(path), _) => Town::File(path.clone()),
            (None, TownKind::Grid) => Town::Generated(TownSpec::Grid {
                junctions: self.town_size,
                block_m: 100.0,
                lanes: self.lanes,
            }),
            (None, TownKind::Spider) => Town::Generated(TownSpec::Spider {
                arms: self.town_size.max(3),
                circles: 3,
                ring_spacing_m: 90.0,
                lanes: self.lanes,
            }),
            (None, TownKind::Random) => Town::Generated(TownSpec::Random {
                iterations: 20 * self.town_size.max(1),
                seed: self.seed,
                lanes: self.lanes,
            }),
        }
    }

    /// `--town-cache`, else `default`.
    pub fn town_cache_or(&self, default: &Path) -> PathBuf {
        self.town_cache
            .clone()
            .unwrap_or_else(|| default.to_owned())
    }

    /// `--town-cache`, else the system's temporary directory (`evaluate`, `render`).
    pub fn town_cache_dir(&self) -> PathBuf {
        self.town_cache_or(&std::env::temp_dir().join("mvdata-towns"))
    }

    /// The network file, generated into (or found in) `--town-cache` or the temporary one.
    pub fn net_file(&self) -> Result<PathBuf> {
        self.net_file_in(&self.town_cache_dir())
    }

    /// The network file, generated into (or found in) `cache_dir` if it is a generated town.
    pub fn net_file_in(&self, cache_dir: &Path) -> Result<PathBuf> {
        let town = self.town();
        town.net_file(cache_dir)
            .with_context(|| format!("preparing town {}", town.name()))
    }

    /// The plan these options and `sensors` describe (without the vehicles).
    pub fn plan_spec(&self, sensors: SensorArgs) -> PlanSpec {
        PlanSpec {
            town: self.town(),
            routes: self.routes,
            seed: self.seed,
            distinct_routes: self.distinct_routes,
            route_length_m: self.route_length_m,
            traffic: self.traffic,
            pedestrians: self.pedestrians,
            max_per_km: self.max_per_km,
            traffic_radius_m: self.traffic_radius_m,
            scenario_rate_per_min: self.scenario_rate,
            blocked_after_s: self.blocked_after_s,
            augmented_camera: !sensors.no_augmented_camera,
            camera_noise: sensors.camera_noise,
            camera: !sensors.no_camera,
        }
    }

    pub fn limits(&self) -> EpisodeLimits {
        EpisodeLimits {
            blocked_after_s: self.blocked_after_s,
            ..EpisodeLimits::default()
        }
    }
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
                assert_eq!(
                    mvdata_schemas::PhysicsLayout::from(v.layout),
                    mvdata_schemas::PhysicsLayout::default()
                );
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
