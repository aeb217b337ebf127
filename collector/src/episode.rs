//! One episode without sensors: the traffic scene, the ego's dynamics driven by a `Driver`
//! (the expert, or a scripted driver in tests), route tracking and the infraction monitor.
//! An observer sees every step (recording builds on it).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::record::RecordError;
use mvdata_schemas::VehicleProfile;
use mvdata_sim::STEP_LENGTH_S;
use mvdata_sim::road_map::RoadMap;
use mvdata_sim::route::EgoRoute;
use mvdata_sim::scene::{EgoShape, NearbyActor, RouteSignalState, ScenarioEvent};
use mvdata_sim::{Pose2, VehicleClass};
use mvdata_traffic::scenarios::ScenarioSettings;
use mvdata_traffic::{SceneConfig, TrafficScene};

use mvdata_sim::driver::{Driver, Observation, Plan};
use mvdata_sim::dynamics::{Control, Vehicle, VehicleState};
use mvdata_sim::expert::{Expert, ExpertRules};
use mvdata_sim::infractions::{EpisodeEnd, EpisodeLimits, Infraction, InfractionMonitor, Scores};
use mvdata_sim::route_tracker::{RouteProgress, RouteTracker};
use mvdata_sim::standing::{StandingSpell, StandingWatch};

/// Vehicles within this radius of the ego are read every step (the LiDAR's range), m.
pub const PERCEPTION_RADIUS_M: f64 = 85.0;
// Traffic kept around the ego starts out of what the recorder reads.
const _: () = assert!(PERCEPTION_RADIUS_M < mvdata_traffic::around::CLEAR_OF_EGO_M);

/// What an episode is made of.
#[derive(Debug, Clone)]
pub struct EpisodeConfig {
    pub profile: VehicleProfile,
    pub net_file: PathBuf,
    pub seed: u64,
    pub background_vehicles: usize,
    pub pedestrians: usize,
    /// Background vehicles per lane-km and pedestrians per sidewalk-km at most (0: no cap).
    pub max_per_km: f64,
    /// Background road users live within this radius of the ego (0: over the whole town), m.
    pub traffic_radius_m: f64,
    pub scenarios: ScenarioSettings,
    pub route_length_m: f64,
    pub limits: EpisodeLimits,
}

/// Everything known at one step, after the driver chose its control.
#[derive(Debug)]
pub struct StepView<'a> {
    pub step: u64,
    pub time_s: f64,
    pub state: &'a VehicleState,
    pub control: &'a Control,
    pub plan: &'a Plan,
    pub progress: RouteProgress,
    pub route: &'a EgoRoute,
    pub nearby: &'a [NearbyActor],
    pub signals: &'a [RouteSignalState],
    /// Infractions detected at this step.
    pub events: &'a [Infraction],
    /// Scenario events that started in the step before this one.
    pub scenario_events: &'a [ScenarioEvent],
}

/// The result of an episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    pub vehicle: String,
    pub seed: u64,
    /// How it ended; `None` when the observer stopped it early.
    pub end: Option<EpisodeEnd>,
    pub steps: u64,
    pub time_s: f64,
    pub route_length_m: f64,
    pub left_turns: usize,
    pub right_turns: usize,
    pub scores: Scores,
    pub infractions: Vec<Infraction>,
    /// The scenario events, as they started.
    #[serde(default)]
    pub scenarios: Vec<ScenarioEvent>,
    /// Every spell of standing of at least 20 s, with why the plan stood
    /// ([`mvdata_sim::standing`]).
    #[serde(default)]
    pub standing: Vec<StandingSpell>,
    /// Background vehicles and people removed from jams ([`mvdata_traffic::jams`]).
    #[serde(default)]
    pub jams_cleared: mvdata_traffic::jams::JamsCleared,
    /// The background fleets the net took (`--traffic` and `--pedestrians`, capped by
    /// `--max-per-km`).
    #[serde(default)]
    pub fleet: mvdata_traffic::Fleet,
}

/// Wall-clock seconds of the loop's own stages (for benchmarks; never recorded).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct LoopTimings {
    /// SUMO: stepping, readout of nearby vehicles and signals.
    pub sumo_s: f64,
    /// ... of which inside SUMO's own step.
    pub sumo_step_s: f64,
    /// The driver (expert) and the ego dynamics.
    pub drive_s: f64,
}

/// What the observer wants after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    Continue,
    /// End the episode here (its summary says how far it got).
    Stop,
}

/// Why an episode could not run to its end.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error(transparent)]
    Traffic(#[from] mvdata_traffic::TrafficError),
    /// The observer (the recorder, or a sensor capture) failed.
    #[error(transparent)]
    Observer(#[from] RecordError),
    /// The driver (a learned policy) failed at a step.
    #[error("the driver failed at {time_s:.2} s")]
    Driver {
        time_s: f64,
        source: mvdata_sim::driver::DriveError,
    },
}

/// An observer of every step; it may read the scene (e.g. the traffic lights for sensors).
pub type Observer<'a> =
    &'a mut dyn FnMut(&StepView<'_>, &mut TrafficScene) -> Result<Flow, RecordError>;

/// A scene set-up hook (for scripted scenarios in tests: parked cars, forced lights).
pub type SceneHook<'a> = &'a mut dyn FnMut(&mut TrafficScene) -> mvdata_traffic::Result<()>;

/// Makes the episode's driver from its planned route and the road map.
pub type MakeDriver<'a, 'd> = &'a mut dyn FnMut(&EgoRoute, &RoadMap) -> Box<dyn Driver + 'd>;

/// Runs an episode to its end. `make_driver` gets the planned route and the road map; `setup`
/// may change the scene before the first step; `observer` sees every step.
pub fn run_episode(
    config: &EpisodeConfig,
    make_driver: MakeDriver<'_, '_>,
    setup: Option<SceneHook<'_>>,
    observer: Observer<'_>,
) -> Result<(EpisodeSummary, LoopTimings), EpisodeError> {
    let profile = &config.profile;
    let e = &profile.extent;
    let mut scene = TrafficScene::start(&SceneConfig {
        net_file: config.net_file.clone(),
        seed: config.seed,
        background_vehicles: config.background_vehicles,
        pedestrians: config.pedestrians,
        max_per_km: config.max_per_km,
        traffic_radius_m: config.traffic_radius_m,
        scenarios: config.scenarios,
        route_length_m: config.route_length_m,
        ego: EgoShape {
            length_m: e.length_m,
            width_m: e.width_m,
            height_m: e.height_m,
            vclass: ego_class(profile),
        },
    })?;
    if let Some(setup) = setup {
        setup(&mut scene)?;
    }
    let route = scene.route.clone();
    let start = scene.start_pose();
    let mut vehicle = Vehicle::new(profile, start.position, start.yaw_rad);
    let mut driver = make_driver(&route, &scene.road_map);
    let mut tracker = RouteTracker::new();
    let mut monitor = InfractionMonitor::new(&route, e.length_m, e.width_m, config.limits);
    let mut step: u64 = 0;
    let mut timings = LoopTimings::default();
    let mut scenarios = Vec::new();
    let mut standing = StandingWatch::new();
    let end = loop {
        let readout_started = std::time::Instant::now();
        let time_s = step as f64 * STEP_LENGTH_S;
        let state = vehicle.state();
        let position = state.position_m;
        let nearby = scene.nearby_actors(position, PERCEPTION_RADIUS_M)?;
        let signals = scene.route_signal_states()?;
        let scenario_events = scene.take_scenario_events();
        let lights = if driver.wants_lights(step) {
            Some(scene.traffic_light_states()?)
        } else {
            None
        };
        timings.sumo_s += readout_started.elapsed().as_secs_f64();
        let drive_started = std::time::Instant::now();
        let progress = tracker.update(&route, position);
        let events = monitor
            .update(time_s, &state, progress, &route, &nearby, &signals)
            .to_vec();
        let (control, plan) = driver
            .drive(&Observation {
                step,
                time_s,
                state: &state,
                route: &route,
                progress,
                nearby: &nearby,
                signals: &signals,
                lights: lights.as_ref(),
            })
            .map_err(|source| EpisodeError::Driver { time_s, source })?;
        standing.update(time_s, state.speed_mps(), progress.s_m, position, &plan);
        timings.drive_s += drive_started.elapsed().as_secs_f64();
        let flow = observer(
            &StepView {
                step,
                time_s,
                state: &state,
                control: &control,
                plan: &plan,
                progress,
                route: &route,
                nearby: &nearby,
                signals: &signals,
                events: &events,
                scenario_events: &scenario_events,
            },
            &mut scene,
        )
        .map_err(EpisodeError::Observer)?;
        scenarios.extend(scenario_events);
        if let Some(end) = monitor.end() {
            break Some(end);
        }
        if flow == Flow::Stop {
            break None;
        }
        let drive_started = std::time::Instant::now();
        vehicle.step(control, STEP_LENGTH_S);
        let next = vehicle.state();
        timings.drive_s += drive_started.elapsed().as_secs_f64();
        let step_started = std::time::Instant::now();
        scene.set_ego_waits_for(plan.blocker.as_deref());
        timings.sumo_step_s += scene.step_timed(
            Pose2 {
                position: next.position_m,
                yaw_rad: next.yaw_rad,
            },
            next.speed_mps(),
        )?;
        timings.sumo_s += step_started.elapsed().as_secs_f64();
        step += 1;
    };
    let jams_cleared = scene.jams_cleared();
    let fleet = scene.fleet();
    scene.close()?;
    let summary = EpisodeSummary {
        vehicle: profile.id.clone(),
        seed: config.seed,
        end,
        steps: step + 1,
        time_s: step as f64 * STEP_LENGTH_S,
        route_length_m: route.length_m(),
        left_turns: route.left_turns,
        right_turns: route.right_turns,
        scores: monitor.scores(),
        infractions: monitor.events().to_vec(),
        scenarios,
        standing: standing.finish(),
        jams_cleared,
        fleet,
    };
    Ok((summary, timings))
}

/// The driver maker of an expert-driven episode: the rule-based expert for `profile` on the
/// road map its route was planned on.
pub fn expert_driver(
    profile: &VehicleProfile,
) -> impl FnMut(&EgoRoute, &RoadMap) -> Box<dyn Driver> {
    move |route, map| {
        Box::new(Expert::on_road_map(
            profile,
            route,
            map,
            ExpertRules::default(),
        ))
    }
}

/// The SUMO vehicle class a vehicle drives as (its routes keep to that class's lanes): a truck
/// over 3.5 t, a van by its height, else a car ([`VehicleClass::of_vehicle`]).
pub fn ego_class(profile: &VehicleProfile) -> VehicleClass {
    VehicleClass::of_vehicle(profile.mass_kg, profile.extent.height_m)
}
