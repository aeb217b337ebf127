//! Real-world networks as users bring them: OpenStreetMap imports with sidewalks, bike and bus
//! lanes, and compressed nets. The nets are the ones SUMO's own package ships (in the project's
//! venv), so nothing here was made for these tests.

use std::io::Write;
use std::path::PathBuf;

use mvdata_sim::{RouteRequest, VehicleClass, plan_route};
use mvdata_traffic::net_check::{check_net_file, read_net_xml};
use mvdata_traffic::{SceneConfig, Sumo, SumoConfig, Town, TrafficScene};

use crate::{MKZ, grid_net, sumo_lock};

/// A net of SUMO's package (its `tools/game` scenarios).
fn shipped_net(relative: &str) -> PathBuf {
    let path = mvdata_traffic::tools::sumo_home()
        .join("tools/game")
        .join(relative);
    assert!(
        path.is_file(),
        "{} is not in SUMO's package",
        path.display()
    );
    path
}

/// The road map of a net as SUMO loads it.
fn road_map_of(net: &std::path::Path) -> mvdata_sim::road_map::RoadMap {
    let mut sumo = Sumo::start(&SumoConfig::new(net, 1)).unwrap();
    let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
    sumo.close().unwrap();
    map
}

/// A passenger car's route of `length_m` with `seed`.
fn car_route(
    map: &mvdata_sim::road_map::RoadMap,
    seed: u64,
    length_m: f64,
) -> mvdata_sim::EgoRoute {
    plan_route(
        map,
        RouteRequest {
            length_m,
            seed,
            vclass: VehicleClass::Passenger,
        },
    )
    .unwrap()
}

/// An OpenStreetMap import of a city (SUMO's A10KW scenario): many of its lanes are sidewalks,
/// bike or bus lanes. Every ego route uses only lanes a passenger car may use, and SUMO takes the
/// ego onto it.
#[test]
fn ego_routes_on_an_osm_city_use_only_lanes_for_its_class() {
    let _lock = sumo_lock();
    let net = shipped_net("A10KW/osm.net.xml");
    let map = road_map_of(&net);
    let closed = map
        .lanes
        .iter()
        .filter(|l| !l.internal && !l.allows("passenger"))
        .count();
    assert!(closed > 100, "the net has lanes cars may not use: {closed}");
    for seed in 0..6 {
        let route = car_route(&map, seed, 300.0);
        for p in &route.points {
            let lane = map.lane(&p.lane_id).unwrap();
            assert!(
                lane.allows("passenger"),
                "seed {seed}: {} allows only {:?}",
                lane.id,
                lane.allowed
            );
        }
    }
    for seed in 0..3 {
        let scene = TrafficScene::start(&SceneConfig {
            net_file: net.clone(),
            seed,
            background_vehicles: 20,
            pedestrians: 0,
            max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
            traffic_radius_m: 0.0,
            scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
            route_length_m: 300.0,
            ego: MKZ,
        })
        .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(scene.route.length_m() > 299.0);
        scene.close().unwrap();
    }
}

/// A gzip-compressed net (the form SUMO ships many in) is checked, named and read as the
/// plain one, and SUMO runs it.
#[test]
fn a_compressed_net_loads_as_it_is() {
    let _lock = sumo_lock();
    let plain = grid_net();
    let dir = tempfile::tempdir().unwrap();
    let compressed = dir.path().join("town.net.xml.gz");
    let mut gz = flate2::write::GzEncoder::new(
        std::fs::File::create(&compressed).unwrap(),
        flate2::Compression::default(),
    );
    gz.write_all(&std::fs::read(&plain).unwrap()).unwrap();
    gz.finish().unwrap();
    check_net_file(&compressed).unwrap();
    assert_eq!(
        read_net_xml(&compressed).unwrap(),
        std::fs::read(&plain).unwrap()
    );
    let town = Town::File(compressed.clone());
    assert_eq!(town.name(), "town");
    assert_eq!(town.net_file(dir.path()).unwrap(), compressed);
    // A truncated compressed net is refused, naming the file.
    let bytes = std::fs::read(&compressed).unwrap();
    let truncated = dir.path().join("cut.net.xml.gz");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let error = check_net_file(&truncated).unwrap_err().to_string();
    assert!(error.contains("cut.net.xml.gz"), "{error}");
    // SUMO's own compressed city (Ingolstadt) runs with the ego on it.
    let scene = TrafficScene::start(&SceneConfig {
        net_file: shipped_net("fkk_in/ingolstadt.net.xml.gz"),
        seed: 0,
        background_vehicles: 20,
        pedestrians: 0,
        max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
        traffic_radius_m: 0.0,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
        route_length_m: 300.0,
        ego: MKZ,
    })
    .unwrap();
    scene.close().unwrap();
}

/// A game scenario's net (SUMO's bs3d: Braunschweig, imported from OpenStreetMap) switches
/// between signal programs that hold a phase for 1000 s, so some connections are red for
/// longer than any route lasts. Their signals are read with their programs, and routes never
/// take them (an ego stood at one for the whole of its route's time).
#[test]
fn routes_never_wait_at_a_signal_that_stays_red_for_minutes() {
    use mvdata_sim::route::ROUTE_LONGEST_RED_S;
    let _lock = sumo_lock();
    let net = shipped_net("bs3d/bs.net.xml");
    let map = road_map_of(&net);
    let mut longest_red = std::collections::BTreeMap::new();
    for link in map.lanes.iter().flat_map(|l| &l.links) {
        if let Some(s) = &link.signal {
            longest_red.insert((s.tls_id.clone(), s.link_index), link.longest_red_s);
        }
    }
    let closed = longest_red
        .values()
        .filter(|r| **r > ROUTE_LONGEST_RED_S)
        .count();
    let normal = longest_red.values().filter(|r| **r <= 60.0).count();
    println!(
        "{} signals: {closed} red for more than {ROUTE_LONGEST_RED_S} s, {normal} for at most 60 s",
        longest_red.len()
    );
    assert!(closed >= 10 && normal >= 2, "{closed} {normal}");
    let mut passed = 0;
    for seed in 0..200 {
        let route = car_route(&map, seed, 200.0);
        for s in &route.signals {
            let red_s = longest_red[&(s.signal.tls_id.clone(), s.signal.link_index)];
            assert!(
                red_s <= ROUTE_LONGEST_RED_S,
                "seed {seed}: {} #{} is red for {red_s} s",
                s.signal.tls_id,
                s.signal.link_index
            );
            passed += 1;
        }
    }
    // The same walks on the net read without the programs take the closed signals.
    let mut unread = map.clone();
    for lane in &mut unread.lanes {
        for link in &mut lane.links {
            link.longest_red_s = 0.0;
        }
    }
    let mut closed_passed = 0;
    for seed in 0..200 {
        let request = RouteRequest {
            length_m: 200.0,
            seed,
            vclass: VehicleClass::Passenger,
        };
        for s in &plan_route(&unread, request).unwrap().signals {
            if longest_red[&(s.signal.tls_id.clone(), s.signal.link_index)] > ROUTE_LONGEST_RED_S {
                closed_passed += 1;
            }
        }
    }
    println!(
        "the routes passed {passed} signals; without the programs read, {closed_passed} closed ones"
    );
    assert!(
        passed >= 3 && closed_passed >= 5,
        "{passed} {closed_passed}"
    );
}

/// Routes change lanes where the way before lets them, not on the edge after a junction: on
/// SUMO's Ingolstadt (many short edges between junctions, where lanes widen into turn lanes),
/// no route changes lanes on an edge it entered through a connection while another connection
/// from the same edge would have led it straight into the lane it changes to (a 27 m edge
/// before gneJ21 had the ego change into a standing queue, and wait for good).
#[test]
fn routes_change_lanes_before_a_junction_not_after_it() {
    use mvdata_sim::route::RoadOption;
    let _lock = sumo_lock();
    let net = shipped_net("fkk_in/ingolstadt.net.xml.gz");
    let map = road_map_of(&net);
    let (mut changes, mut after_junction) = (0, 0);
    for seed in 0..120 {
        let route = car_route(&map, seed, 300.0);
        // The lanes of the route's normal edges in order, each with its option.
        let mut lanes: Vec<(&str, RoadOption)> = Vec::new();
        for p in route.points.iter().filter(|p| !p.in_junction) {
            if lanes.last().is_none_or(|(l, _)| *l != p.lane_id) {
                lanes.push((&p.lane_id, p.option));
            }
        }
        for w in lanes.windows(3) {
            let (before, (entry, option), (exit, _)) = (map.lane(w[0].0).unwrap(), w[1], w[2]);
            let (entry, exit) = (map.lane(entry).unwrap(), map.lane(exit).unwrap());
            let changing = matches!(
                option,
                RoadOption::ChangeLaneLeft | RoadOption::ChangeLaneRight
            );
            if !changing || entry.edge_id != exit.edge_id || before.edge_id == entry.edge_id {
                continue;
            }
            changes += 1;
            // Any lane of the edge before with a connection straight into the exit lane.
            let avoidable = map
                .edge_lanes_for(&before.edge_id, "passenger")
                .iter()
                .any(|l| l.links.iter().any(|k| k.to_lane == exit.id));
            if avoidable {
                after_junction += 1;
                println!(
                    "seed {seed}: {} -> {} on {} ({:.0} m), {} could have led into {}",
                    entry.id, exit.id, entry.edge_id, entry.length_m, before.edge_id, exit.id
                );
            }
        }
    }
    println!("{changes} lane changes after a junction, {after_junction} avoidable");
    assert!(changes >= 10, "too few lane changes to tell: {changes}");
    assert_eq!(after_junction, 0);
}

/// The fleets a net takes: the default generated town keeps its 80 vehicles and 60 people
/// (and the benchmark's 150 vehicles), SUMO's small Ingolstadt and kuehne get as many as 12 per
/// km of their lanes and sidewalks, the cities keep their vehicles, and 0 is no cap.
#[test]
fn small_nets_take_fleets_their_size() {
    use mvdata_traffic::{DEFAULT_MAX_PER_KM, Fleet};
    let _lock = sumo_lock();
    let fleet = |net: &std::path::Path, vehicles: usize, max: f64| {
        let fleet = Fleet::capped(&road_map_of(net), vehicles, 60, max);
        println!("{}: {fleet:?}", net.display());
        (fleet.vehicles, fleet.pedestrians)
    };
    let d = DEFAULT_MAX_PER_KM;
    assert_eq!(fleet(&grid_net(), 80, d), (80, 60));
    assert_eq!(fleet(&grid_net(), 150, d), (150, 60));
    // A10KW's 34 lane-km keep the 80 vehicles; its people start on 1 km of footways (most of
    // its sidewalks are shared with bicycles), 12 of them.
    assert_eq!(fleet(&shipped_net("A10KW/osm.net.xml"), 80, d), (80, 12));
    assert_eq!(fleet(&shipped_net("bs3d/bs.net.xml"), 80, d).0, 80);
    let ingolstadt = shipped_net("fkk_in/ingolstadt.net.xml.gz");
    assert_eq!(fleet(&ingolstadt, 80, d), (31, 16));
    assert_eq!(fleet(&ingolstadt, 20, d), (20, 16));
    assert_eq!(fleet(&ingolstadt, 80, 0.0), (80, 60));
    assert_eq!(fleet(&shipped_net("kuehne/kuehne.net.xml"), 80, d), (26, 0));
}
