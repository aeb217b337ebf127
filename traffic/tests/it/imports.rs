//! OpenStreetMap and OpenDRIVE files given as the town: netconvert converts each into the town
//! cache once, by its content, and the conversion is driven like any SUMO net.
//!
//! The inputs (tests/data) are a hand-written OSM extract of a small street grid with a
//! roundabout, signals, a one-way street and a cycleway, and netconvert's OpenDRIVE export of
//! it (gzip-compressed), which is how CARLA itself makes OpenDRIVE maps from OSM.

use std::path::{Path, PathBuf};

use mvdata_sim::{RouteRequest, VehicleClass, plan_route};
use mvdata_traffic::{SceneConfig, Sumo, SumoConfig, Town, TrafficScene};

use crate::{MKZ, sumo_lock};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn file_name(path: &Path) -> String {
    path.file_name().unwrap().to_string_lossy().into_owned()
}

/// The published nets in a cache directory.
fn nets_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| file_name(&e.unwrap().path()))
        .filter(|n| n.ends_with(".net.xml"))
        .collect();
    names.sort();
    names
}

/// Three episodes' scenes start on the net, with 300 m routes on lanes a car may use.
fn drive(net: &Path) {
    for seed in 0..3 {
        let scene = TrafficScene::start(&SceneConfig {
            net_file: net.to_owned(),
            seed,
            background_vehicles: 15,
            pedestrians: 0,
            max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
            traffic_radius_m: 0.0,
            scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
            route_length_m: 300.0,
            ego: MKZ,
        })
        .unwrap_or_else(|e| panic!("seed {seed} on {}: {e}", net.display()));
        assert!(scene.route.length_m() > 299.0, "seed {seed}");
        for p in &scene.route.points {
            let lane = scene.road_map.lane(&p.lane_id).unwrap();
            assert!(lane.allows("passenger"), "seed {seed}: {}", lane.id);
        }
        scene.close().unwrap();
    }
}

#[test]
fn an_openstreetmap_file_is_converted_once_by_its_content_and_driven() {
    let _lock = sumo_lock();
    let cache = tempfile::tempdir().unwrap();
    let town = Town::File(data("grid-town.osm"));
    assert_eq!(town.name(), "grid-town");
    let net = town.net_file(cache.path()).unwrap();
    let name = file_name(&net);
    assert!(
        name.starts_with("grid-town-osm-") && name.ends_with(".net.xml"),
        "{name}"
    );
    let text = std::fs::read_to_string(&net).unwrap();
    // What the import options promise: OSM's two signalised crossings as fixed-time lights,
    // the roundabout, the cycleway kept as a lane closed to cars, street names, no tool
    // header (so the same file converts to the same bytes anywhere).
    assert_eq!(text.matches("<tlLogic ").count(), 2, "traffic lights");
    assert_eq!(text.matches("type=\"static\"").count(), 2);
    assert!(text.contains("<roundabout "), "the roundabout");
    assert!(text.contains("type=\"highway.cycleway\">"), "the cycleway");
    assert!(text.contains("name=\"Hauptstrasse\""));
    assert!(!text.contains("<!-- generated on"));

    // Asked again: the cached conversion, untouched.
    let modified = std::fs::metadata(&net).unwrap().modified().unwrap();
    assert_eq!(town.net_file(cache.path()).unwrap(), net);
    assert_eq!(
        std::fs::metadata(&net).unwrap().modified().unwrap(),
        modified
    );
    // Another cache converts it to the same bytes.
    let other = tempfile::tempdir().unwrap();
    let again = town.net_file(other.path()).unwrap();
    assert_eq!(file_name(&again), name);
    assert_eq!(std::fs::read_to_string(&again).unwrap(), text);
    // A changed file is a new conversion, next to the old one.
    let edited = other.path().join("grid-town.osm");
    std::fs::write(
        &edited,
        std::fs::read_to_string(data("grid-town.osm"))
            .unwrap()
            .replace("Hauptstrasse", "Hauptallee"),
    )
    .unwrap();
    let changed = Town::File(edited).net_file(cache.path()).unwrap();
    assert_ne!(changed, net);
    assert_eq!(nets_in(cache.path()).len(), 2);

    drive(&net);
}

/// Routes follow the lane permissions of the ego's class: the grid's service road is open to
/// vans (SUMO's `delivery`) and closed to cars, so some van routes take it and no car route
/// does; every route of each class uses only lanes for that class.
#[test]
fn routes_follow_the_lane_permissions_of_the_vehicle_class() {
    let _lock = sumo_lock();
    let cache = tempfile::tempdir().unwrap();
    let net = Town::File(data("grid-town.osm"))
        .net_file(cache.path())
        .unwrap();
    let mut sumo = Sumo::start(&SumoConfig::new(&net, 1)).unwrap();
    let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
    sumo.close().unwrap();
    let service = |lane_id: &str| lane_id.starts_with("1100_") || lane_id.starts_with("-1100_");
    let mut van_on_service = 0;
    for vclass in [
        VehicleClass::Passenger,
        VehicleClass::Delivery,
        VehicleClass::Truck,
    ] {
        for seed in 0..30 {
            let route = plan_route(
                &map,
                RouteRequest {
                    length_m: 600.0,
                    seed,
                    vclass,
                },
            )
            .unwrap_or_else(|e| panic!("{vclass:?} seed {seed}: {e}"));
            for p in &route.points {
                let lane = map.lane(&p.lane_id).unwrap();
                assert!(
                    lane.allows(vclass.sumo_name()),
                    "{vclass:?} seed {seed}: {} allows {:?}",
                    lane.id,
                    lane.allowed
                );
            }
            if vclass == VehicleClass::Delivery && route.points.iter().any(|p| service(&p.lane_id))
            {
                van_on_service += 1;
            }
        }
    }
    assert!(van_on_service > 0, "no van route took the service road");
}

#[test]
fn an_opendrive_file_is_converted_with_all_its_lanes_and_driven() {
    let _lock = sumo_lock();
    let cache = tempfile::tempdir().unwrap();
    let town = Town::File(data("grid-town.xodr.gz"));
    assert_eq!(town.name(), "grid-town");
    let net = town.net_file(cache.path()).unwrap();
    let name = file_name(&net);
    assert!(name.starts_with("grid-town-xodr-"), "{name}");
    let text = std::fs::read_to_string(&net).unwrap();
    // OpenDRIVE's lane types come through: driving lanes and the cycleway's biking lane,
    // and the signals the file carries are its traffic lights.
    assert!(text.contains("type=\"driving\""));
    assert!(text.contains("type=\"biking\""));
    assert!(text.matches("<tlLogic ").count() >= 1, "traffic lights");
    // A lane closed to every class (OpenDRIVE's `restricted`: the service road) allows none in
    // the road map, although SUMO lists no allowed class for it, as for a lane open to all.
    let closed: Vec<&str> = text
        .split("<lane id=\"")
        .skip(1)
        .filter(|l| l.split('>').next().unwrap().contains("disallow=\"all\""))
        .map(|l| l.split('"').next().unwrap())
        .collect();
    assert!(!closed.is_empty(), "the restricted lanes");
    let mut sumo = Sumo::start(&SumoConfig::new(&net, 1)).unwrap();
    let map = mvdata_traffic::road_map::snapshot(&mut sumo).unwrap();
    sumo.close().unwrap();
    for id in &closed {
        let lane = map.lane(id).unwrap();
        assert!(lane.allowed.is_empty(), "{id}");
        for vclass in ["passenger", "delivery", "truck"] {
            assert!(!lane.allows(vclass), "{id} {vclass}");
        }
    }
    drive(&net);
}

#[test]
fn a_broken_import_is_refused_naming_the_file_and_nothing_is_cached() {
    let _lock = sumo_lock();
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let bytes = std::fs::read(data("grid-town.osm")).unwrap();
    let broken = dir.path().join("cut-off.osm");
    std::fs::write(&broken, &bytes[..bytes.len() / 2]).unwrap();
    let error = Town::File(broken).net_file(&cache).unwrap_err().to_string();
    assert!(error.contains("cut-off.osm"), "{error}");
    assert!(error.contains("netconvert"), "{error}");
    assert_eq!(nets_in(&cache), Vec::<String>::new());
    // Nor does a leftover temporary file stay behind.
    let leftovers: Vec<String> = std::fs::read_dir(&cache)
        .unwrap()
        .map(|e| file_name(&e.unwrap().path()))
        .filter(|n| !n.ends_with(".lock"))
        .collect();
    assert_eq!(leftovers, Vec::<String>::new());
}
