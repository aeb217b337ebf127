//! Generated towns, the road map snapshot and ego routes.

use mvdata_sim::geometry::Vec2;
use mvdata_sim::road_map::{MarkingColor, MarkingKind};
use mvdata_sim::route::{ROUTE_SPACING_M, RoadOption};
use mvdata_sim::{RouteRequest, VehicleClass, plan_route};
use mvdata_traffic::{Sumo, SumoConfig, Town, TownSpec};

use crate::{grid_net, sumo_lock, town_cache};

/// Streets have their own limits, 30-80 km/h, as libsumo reports them: one per street (both
/// directions, every block of a grid line), and different streets different limits.
#[test]
fn generated_streets_have_their_own_speed_limits() {
    let _lock = sumo_lock();
    let mut sumo = Sumo::start(&SumoConfig::new(grid_net(), 1)).unwrap();
    let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
    sumo.close().unwrap();
    let limit_kmh = |edge: &str| {
        let lanes: Vec<f64> = map
            .lanes
            .iter()
            .filter(|l| l.edge_id == edge && l.kind().is_carriageway())
            .map(|l| (l.speed_limit_mps * 3.6 * 10.0).round() / 10.0)
            .collect();
        assert_eq!(lanes.len(), 2, "{edge}");
        assert_eq!(
            lanes[0], lanes[1],
            "{edge}: the lanes of an edge share its limit"
        );
        lanes[0]
    };
    // netgenerate's grid: columns A..D, rows 0..3; a row's blocks A0B0, B0C0, C0D0 and its
    // opposite direction are one street.
    for row in 0..4 {
        let street = [
            format!("A{row}B{row}"),
            format!("B{row}C{row}"),
            format!("C{row}D{row}"),
            format!("D{row}C{row}"),
            format!("B{row}A{row}"),
        ];
        let first = limit_kmh(&street[0]);
        for edge in &street {
            assert_eq!(limit_kmh(edge), first, "{edge} is on row {row}'s street");
        }
    }
    let mut limits: Vec<f64> = map
        .lanes
        .iter()
        .filter(|l| !l.internal)
        .map(|l| (l.speed_limit_mps * 3.6).round())
        .collect();
    limits.sort_by(f64::total_cmp);
    limits.dedup();
    assert_eq!(limits, [30.0, 40.0, 50.0, 60.0, 70.0, 80.0]);
}

/// Signals run 40 s cycles, and the junctions of a grid are not in step (each has its own
/// offset), as libsumo runs them.
#[test]
fn generated_signals_cycle_in_40_s_out_of_step() {
    let _lock = sumo_lock();
    let mut sumo = Sumo::start(&SumoConfig::new(grid_net(), 1)).unwrap();
    let ids = sumo.traffic_light_ids().unwrap();
    assert_eq!(ids.len(), 16);
    // Each second for 121 s: every light's state.
    let mut seconds: Vec<Vec<String>> = Vec::new();
    let steps_per_s = (1.0 / mvdata_sim::STEP_LENGTH_S).round() as usize;
    for step in 0..=121 * steps_per_s {
        if step % steps_per_s == 0 {
            let states = ids
                .iter()
                .map(|id| sumo.traffic_light_state(id).unwrap())
                .collect();
            seconds.push(states);
        }
        sumo.step().unwrap();
    }
    sumo.close().unwrap();
    // From the second cycle on (a light's first cycle starts part-way into its program, at
    // its offset).
    for t in 40..=81 {
        assert_eq!(
            seconds[t],
            seconds[t + 40],
            "the states repeat after 40 s (t = {t})"
        );
    }
    // A light is green in one direction for 17 s of its 40 (12 s of them with its crossings,
    // whose right-turning traffic yields: `g`).
    let green_ns = |s: &str| s.starts_with(['g', 'G']);
    let green_s = (40..80).filter(|&t| green_ns(&seconds[t][0])).count();
    assert_eq!(
        green_s,
        17,
        "{:?}",
        (40..80).map(|t| &seconds[t][0]).collect::<Vec<_>>()
    );
    // Out of step: at no second are all 16 lights in the same state, and the first light's
    // switches to green happen at different seconds for different junctions.
    assert!(
        seconds
            .iter()
            .all(|states| states.iter().any(|s| s != &states[0]))
    );
    let first_green: std::collections::BTreeSet<usize> = (0..ids.len())
        .map(|j| {
            (41..=80)
                .find(|&t| green_ns(&seconds[t][j]) && !green_ns(&seconds[t - 1][j]))
                .unwrap()
        })
        .collect();
    assert!(first_green.len() >= 8, "{first_green:?}");
}

#[test]
fn grid_road_map_is_consistent() {
    let _lock = sumo_lock();
    let mut sumo = Sumo::start(&SumoConfig::new(grid_net(), 1)).unwrap();
    let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
    sumo.close().unwrap();
    // 500 m x 500 m with the attached dead ends: 4 x 100 m + 2 x 100 m = 0 .. 500.
    assert_eq!(map.boundary_min, Vec2::new(0.0, 0.0));
    assert_eq!(map.boundary_max, Vec2::new(500.0, 500.0));
    assert_eq!(map.traffic_lights.len(), 16);
    // Every lane's centre-line lies inside the boundary (junction paths within a lane width:
    // the turnarounds at dead ends bulge past the edge ends); widths and limits are sensible.
    for lane in &map.lanes {
        assert!(lane.shape.len() >= 2, "{}", lane.id);
        let tolerance = if lane.internal { lane.width_m } else { 0.01 };
        for p in &lane.shape {
            assert!(map.contains(*p, tolerance), "{} at {p:?}", lane.id);
        }
        assert!((2.0..5.0).contains(&lane.width_m), "{}", lane.id);
        assert!(
            lane.speed_limit_mps > 0.0 && lane.speed_limit_mps <= 80.0 / 3.6 + 0.01,
            "{}",
            lane.id
        );
        for link in &lane.links {
            assert!(
                map.lane(&link.to_lane).is_some(),
                "{} -> {}",
                lane.id,
                link.to_lane
            );
        }
    }
    // Each edge: its sidewalk, its parking lane and two driving lanes.
    let normal = map.lanes.iter().filter(|l| !l.internal).count();
    assert_eq!(normal, 320, "80 edges x 4 lanes");
    let driving = map
        .lanes
        .iter()
        .filter(|l| !l.internal && l.kind().is_carriageway())
        .count();
    assert_eq!(driving, 160, "80 edges x 2 driving lanes");
    // Markings: dashed white between the two lanes of each edge, yellow centre lines.
    let dashed = map
        .markings
        .iter()
        .filter(|m| m.kind == MarkingKind::Dashed)
        .count();
    let yellow = map
        .markings
        .iter()
        .filter(|m| m.color == MarkingColor::Yellow)
        .count();
    assert_eq!(dashed, 80);
    assert_eq!(yellow, 80, "every grid street is two-way");
    // Stop lines: at the end of each signalised approach lane, across its width.
    assert!(!map.stop_lines.is_empty());
    for stop in &map.stop_lines {
        let lane = map.lane(&stop.lane_id).unwrap();
        let end = *lane.shape.last().unwrap();
        assert!((stop.left.distance(stop.right) - lane.width_m).abs() < 1e-6);
        assert!(stop.left.lerp(stop.right, 0.5).distance(end) < 1e-6);
        assert!(
            stop.signals
                .iter()
                .all(|s| map.traffic_lights.contains(&s.tls_id))
        );
    }
    // 16 junctions plus the 16 dead ends are all junction shapes.
    assert!(map.junctions.len() >= 16);
}

#[test]
fn routes_turn_both_ways_and_are_dense_and_deterministic() {
    let _lock = sumo_lock();
    let mut sumo = Sumo::start(&SumoConfig::new(grid_net(), 1)).unwrap();
    let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
    sumo.close().unwrap();
    for seed in 0..6 {
        let request = RouteRequest {
            length_m: 700.0,
            seed,
            vclass: VehicleClass::Passenger,
        };
        let route = plan_route(&map, request).unwrap();
        assert_eq!(route, plan_route(&map, request).unwrap());
        assert!(
            route.left_turns >= 1 && route.right_turns >= 1,
            "seed {seed}: {} left, {} right",
            route.left_turns,
            route.right_turns
        );
        assert!(
            (route.length_m() - 700.0).abs() <= ROUTE_SPACING_M,
            "{}",
            route.length_m()
        );
        for w in route.points.windows(2) {
            let d = w[0].position.distance(w[1].position);
            assert!(
                (0.5..=1.0 + 1e-9).contains(&d),
                "seed {seed}: spacing {d} at s {}",
                w[0].s_m
            );
            assert!((w[1].s_m - w[0].s_m - ROUTE_SPACING_M).abs() < 1e-9);
        }
        for p in &route.points {
            let lane = map
                .lane(&p.lane_id)
                .unwrap_or_else(|| panic!("unknown lane {}", p.lane_id));
            assert_eq!(lane.internal, p.in_junction);
            if p.in_junction {
                assert!(matches!(
                    p.option,
                    RoadOption::Left | RoadOption::Right | RoadOption::Straight
                ));
            }
        }
        // The SUMO route is the sequence of normal edges of the points.
        let mut edges: Vec<String> = Vec::new();
        for p in route.points.iter().filter(|p| !p.in_junction) {
            let edge = &map.lane(&p.lane_id).unwrap().edge_id;
            if edges.last() != Some(edge) {
                edges.push(edge.clone());
            }
        }
        assert_eq!(edges, route.edges, "seed {seed}");
        assert!(
            route
                .signals
                .windows(2)
                .all(|w| w[0].stop_s_m < w[1].stop_s_m)
        );
    }
    assert_ne!(
        plan_route(
            &map,
            RouteRequest {
                length_m: 700.0,
                seed: 0,
                vclass: VehicleClass::Passenger,
            }
        )
        .unwrap(),
        plan_route(
            &map,
            RouteRequest {
                length_m: 700.0,
                seed: 1,
                vclass: VehicleClass::Passenger,
            }
        )
        .unwrap()
    );
}

#[test]
fn spider_random_and_user_towns_run() {
    let _lock = sumo_lock();
    let towns = [
        Town::Generated(TownSpec::Spider {
            arms: 6,
            circles: 3,
            ring_spacing_m: 90.0,
            lanes: 2,
        }),
        Town::Generated(TownSpec::Random {
            iterations: 60,
            seed: 4,
            lanes: 1,
        }),
        Town::File(grid_net()),
    ];
    for town in towns {
        let net = town.net_file(town_cache()).unwrap();
        assert!(net.is_file());
        // Cached: asking again returns the same file without regenerating it.
        let modified = std::fs::metadata(&net).unwrap().modified().unwrap();
        assert_eq!(town.net_file(town_cache()).unwrap(), net);
        assert_eq!(
            std::fs::metadata(&net).unwrap().modified().unwrap(),
            modified
        );
        let mut sumo = Sumo::start(&SumoConfig::new(&net, 1)).unwrap();
        let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
        sumo.close().unwrap();
        let route = plan_route(
            &map,
            RouteRequest {
                length_m: 300.0,
                seed: 2,
                vclass: VehicleClass::Passenger,
            },
        )
        .unwrap();
        assert!(
            route.length_m() >= 299.0,
            "{}: {}",
            town.name(),
            route.length_m()
        );
    }
    let missing = Town::File("/no/such/city.net.xml".into())
        .net_file(town_cache())
        .unwrap_err();
    assert!(missing.to_string().contains("/no/such/city.net.xml"));
}
