//! Infraction detection against scripted egos in the real SUMO: running red lights, hitting a
//! parked vehicle, standing still forever, leaving the route; each gets its event and score.

use std::sync::{Mutex, MutexGuard};

use mvdata_collector::episode::{EpisodeConfig, EpisodeSummary, Flow, run_episode};
use mvdata_schemas::VehicleProfile;
use mvdata_sim::RoadMap;
use mvdata_sim::driver::{DriveError, Driver, Observation, Plan};
use mvdata_sim::dynamics::Control;
use mvdata_sim::expert::{Expert, ExpertRules};
use mvdata_sim::geometry::{Vec2, arc_lengths};
use mvdata_sim::infractions::{
    EpisodeEnd, EpisodeLimits, InfractionKind, PENALTY_COLLISION_STATIC, PENALTY_RED_LIGHT,
};
use mvdata_sim::route::EgoRoute;
use mvdata_traffic::{Town, TownSpec, TrafficScene};

static SUMO: Mutex<()> = Mutex::new(());

fn lock() -> MutexGuard<'static, ()> {
    SUMO.lock().unwrap_or_else(|p| p.into_inner())
}

fn mkz() -> VehicleProfile {
    mvdata_schemas::catalogue()
        .iter()
        .find(|p| p.id == "vehicle.lincoln.mkz_2017")
        .unwrap()
        .clone()
}

fn config(seed: u64, limits: EpisodeLimits) -> EpisodeConfig {
    EpisodeConfig {
        profile: mkz(),
        net_file: Town::Generated(TownSpec::default())
            .net_file(std::path::Path::new(env!("CARGO_TARGET_TMPDIR")))
            .unwrap(),
        seed,
        background_vehicles: 0,
        pedestrians: 0,
        max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
        traffic_radius_m: 0.0,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
        route_length_m: 300.0,
        limits,
    }
}

fn expert(rules: ExpertRules) -> impl FnMut(&EgoRoute, &RoadMap) -> Box<dyn Driver> {
    let profile = mkz();
    move |route, map| Box::new(Expert::on_road_map(&profile, route, map, rules)) as Box<dyn Driver>
}

fn run(
    config: &EpisodeConfig,
    make: &mut dyn FnMut(&EgoRoute, &RoadMap) -> Box<dyn Driver>,
    setup: &mut dyn FnMut(&mut TrafficScene) -> mvdata_traffic::Result<()>,
) -> (EpisodeSummary, EgoRoute) {
    let _lock = lock();
    let mut route = None;
    let summary = run_episode(config, make, Some(setup), &mut |view, _| {
        if route.is_none() {
            route = Some(view.route.clone());
        }
        Ok(Flow::Continue)
    })
    .unwrap()
    .0;
    (summary, route.unwrap())
}

#[test]
fn running_red_lights_is_detected_at_each_stop_line() {
    let rules = ExpertRules {
        obey_lights: false,
        ..ExpertRules::default()
    };
    let (summary, route) = run(
        &config(3, EpisodeLimits::default()),
        &mut expert(rules),
        &mut |scene| scene.force_all_lights('r'),
    );
    assert_eq!(summary.end, Some(EpisodeEnd::Completed));
    let crossed: Vec<_> = route
        .signals
        .iter()
        .filter(|s| s.stop_s_m < route.length_m() - 5.0)
        .collect();
    assert!(!crossed.is_empty(), "the route passes no signal");
    let reds: Vec<_> = summary
        .infractions
        .iter()
        .filter(|e| e.kind == InfractionKind::RedLight)
        .collect();
    assert_eq!(reds.len(), crossed.len(), "{:?}", summary.infractions);
    assert_eq!(summary.infractions.len(), reds.len());
    for (event, signal) in reds.iter().zip(&crossed) {
        // Detected as the front bumper crosses the line: the centre is half a car length back.
        let stop_point =
            route.points[route.points.partition_point(|p| p.s_m < signal.stop_s_m)].position;
        let distance = event.position.distance(stop_point);
        assert!(
            (distance - 4.9017 / 2.0).abs() < 1.0,
            "event {distance} m from the stop line"
        );
        assert_eq!(
            event.other.as_deref(),
            Some(format!("{}#{}", signal.signal.tls_id, signal.signal.link_index).as_str())
        );
    }
    let expected_ip = PENALTY_RED_LIGHT.powi(crossed.len() as i32);
    assert!((summary.scores.infraction_penalty - expected_ip).abs() < 1e-9);
    assert_eq!(summary.scores.route_completion, 100.0);
    assert!((summary.scores.driving_score - 100.0 * expected_ip).abs() < 1e-6);
    assert!(!summary.scores.is_clean());
}

#[test]
fn the_expert_waits_at_a_red_light_forever_and_is_blocked() {
    let limits = EpisodeLimits {
        blocked_after_s: 20.0,
        ..EpisodeLimits::default()
    };
    let (summary, route) = run(
        &config(3, limits),
        &mut expert(ExpertRules::default()),
        &mut |scene| scene.force_all_lights('r'),
    );
    assert_eq!(summary.end, Some(EpisodeEnd::Blocked));
    // No red light was run; it stopped before the first stop line.
    assert_eq!(summary.infractions.len(), 1, "{:?}", summary.infractions);
    assert_eq!(summary.infractions[0].kind, InfractionKind::Blocked);
    let first_stop = route.signals[0].stop_s_m;
    let rc = summary.scores.route_completion;
    assert!(rc < 100.0 * first_stop / route.length_m(), "RC {rc}");
    assert!(
        rc > 100.0 * (first_stop - 15.0) / route.length_m(),
        "stopped far before the line: RC {rc}"
    );
    assert!((summary.scores.infraction_penalty - 1.0).abs() < 1e-12);
    assert!((summary.scores.driving_score - rc).abs() < 1e-9);
}

/// A lane position (along the lane's centre-line) for a route point.
fn lane_position(scene: &TrafficScene, route_s: f64) -> (String, f64) {
    let point = &scene.route.points[scene.route.points.partition_point(|p| p.s_m < route_s)];
    let lane = scene.road_map.lane(&point.lane_id).unwrap();
    let cumulative = arc_lengths(&lane.shape);
    let (mut best, mut best_s) = (f64::MAX, 0.0);
    for (i, w) in lane.shape.windows(2).enumerate() {
        for k in 0..=20 {
            let p = w[0].lerp(w[1], k as f64 / 20.0);
            if p.distance(point.position) < best {
                best = p.distance(point.position);
                best_s = cumulative[i] + (cumulative[i + 1] - cumulative[i]) * k as f64 / 20.0;
            }
        }
    }
    (lane.id.clone(), best_s)
}

#[test]
fn hitting_a_parked_vehicle_is_one_static_collision() {
    let rules = ExpertRules {
        avoid_vehicles: false,
        obey_lights: false,
        ..ExpertRules::default()
    };
    let mut parked_at = Vec2::default();
    let (summary, _) = run(
        &config(5, EpisodeLimits::default()),
        &mut expert(rules),
        &mut |scene| {
            scene.force_all_lights('G')?;
            // On the first edge, far enough from the start to be at speed.
            let start_edge_len = scene
                .road_map
                .lane(&scene.route.points[0].lane_id)
                .unwrap()
                .length_m;
            let (lane, position) = lane_position(scene, (start_edge_len - 10.0).min(60.0));
            scene.add_parked_vehicle(&lane, position, "vehicle.audi.a2")?;
            scene.sumo().step()?;
            parked_at = scene.nearby_vehicles(scene.start_pose().position, 200.0)?[0]
                .pose
                .position;
            Ok(())
        },
    );
    let collisions: Vec<_> = summary
        .infractions
        .iter()
        .filter(|e| e.kind == InfractionKind::CollisionStatic)
        .collect();
    assert_eq!(collisions.len(), 1, "{:?}", summary.infractions);
    assert_eq!(summary.infractions.len(), 1);
    assert_eq!(collisions[0].other.as_deref(), Some("parked.1"));
    // At first contact the centres are about half of both lengths apart.
    let d = collisions[0].position.distance(parked_at);
    assert!(
        d < (4.9017 + 3.7054) / 2.0 + 0.5,
        "contact {d} m from the parked car"
    );
    assert!((summary.scores.infraction_penalty - PENALTY_COLLISION_STATIC).abs() < 1e-9);
    assert_eq!(summary.end, Some(EpisodeEnd::Completed));
}

/// Brakes forever.
struct Stands;
impl Driver for Stands {
    fn drive(&mut self, _: &Observation<'_>) -> Result<(Control, Plan), DriveError> {
        Ok((
            Control {
                throttle: 0.0,
                steer: 0.0,
                brake: 1.0,
            },
            empty_plan(),
        ))
    }
}

/// Full throttle, full left lock.
struct Circles;
impl Driver for Circles {
    fn drive(&mut self, _: &Observation<'_>) -> Result<(Control, Plan), DriveError> {
        Ok((
            Control {
                throttle: 0.5,
                steer: 1.0,
                brake: 0.0,
            },
            empty_plan(),
        ))
    }
}

fn empty_plan() -> Plan {
    Plan {
        path: Vec::new(),
        target_speed_mps: 0.0,
        aim_point: Vec2::default(),
        command: mvdata_sim::route::RoadOption::LaneFollow,
        in_junction: false,
        vehicle_hazard: false,
        walker_hazard: false,
        light_hazard: false,
        leader: None,
        blocker: None,
        policy: None,
    }
}

#[test]
fn standing_still_forever_is_blocked_after_the_threshold() {
    let limits = EpisodeLimits {
        blocked_after_s: 30.0,
        ..EpisodeLimits::default()
    };
    let (summary, _) = run(
        &config(2, limits),
        &mut |_, _| Box::new(Stands),
        &mut |_| Ok(()),
    );
    assert_eq!(summary.end, Some(EpisodeEnd::Blocked));
    assert_eq!(summary.infractions.len(), 1);
    let event = &summary.infractions[0];
    assert_eq!(event.kind, InfractionKind::Blocked);
    assert!((event.time_s - 30.05).abs() < 0.11, "{}", event.time_s);
    // It never moved: RC is the half car length the start pose already covers.
    assert!(
        summary.scores.route_completion < 1.5,
        "{}",
        summary.scores.route_completion
    );
    assert_eq!(summary.scores.infraction_penalty, 1.0);
}

#[test]
fn leaving_the_route_ends_the_episode() {
    let (summary, _) = run(
        &config(2, EpisodeLimits::default()),
        &mut |_, _| Box::new(Circles),
        &mut |_| Ok(()),
    );
    // Circling at full lock stays within one turning circle: it either deviates (a circle of
    // over 30 m off the route is impossible at 4.3 m radius) or times out standing nowhere.
    assert!(
        matches!(
            summary.end,
            Some(EpisodeEnd::RouteTimeout | EpisodeEnd::RouteDeviation)
        ),
        "{:?}",
        summary.end
    );
    assert!(summary.scores.route_completion < 10.0);
}

#[test]
fn episodes_are_deterministic() {
    let cfg = EpisodeConfig {
        background_vehicles: 40,
        pedestrians: 0,
        max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
        traffic_radius_m: 0.0,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
        ..config(9, EpisodeLimits::default())
    };
    let a = run(&cfg, &mut expert(ExpertRules::default()), &mut |_| Ok(())).0;
    let b = run(&cfg, &mut expert(ExpertRules::default()), &mut |_| Ok(())).0;
    assert_eq!(a, b);
}
