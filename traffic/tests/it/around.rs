//! Traffic around the ego (`mvdata_traffic::around`): the fleet lives within the radius,
//! replacements start out of the sensors' view, and the ego sees the town-wide density.

use std::collections::BTreeSet;

use mvdata_traffic::around::{CLEAR_OF_EGO_M, GRID_TOWN_RADIUS_M, REMOVE_MARGIN_M};
use mvdata_traffic::{SceneConfig, TrafficError, TrafficScene};

use crate::{scene_config, sumo_lock};

const STEPS: usize = 1200;
const EGO_SPEED_MPS: f64 = 8.0;
/// A replacement starts with its front on a lane's centre-line [`CLEAR_OF_EGO_M`] or more
/// from the ego; its centre is first read at most this much nearer, m: half a long vehicle,
/// the lane beside, and its first step.
const FIRST_READ_SLACK_M: f64 = 6.0;

fn config(seed: u64, radius_m: f64) -> SceneConfig {
    let route_length_m = STEPS as f64 * 0.05 * EGO_SPEED_MPS + 20.0;
    SceneConfig {
        pedestrians: 60,
        traffic_radius_m: radius_m,
        ..scene_config(seed, 150, route_length_m)
    }
}

/// What a drive along the route saw.
#[derive(Debug, Default)]
struct Drive {
    /// Mean background vehicles in SUMO.
    simulated: f64,
    /// Mean vehicles and pedestrians within 100 m of the ego, over every 5th step.
    vehicles_near: f64,
    pedestrians_near: f64,
    /// The farthest a background vehicle or pedestrian was from the ego after an upkeep, m.
    farthest_m: f64,
    /// The nearest a replacement was to the ego when first read, m.
    nearest_new_m: f64,
    /// Replacements read.
    new: usize,
}

fn drive(seed: u64, radius_m: f64) -> Drive {
    let mut scene = TrafficScene::start(&config(seed, radius_m)).unwrap();
    let start_s = scene.route.points[0].s_m + crate::MKZ.length_m / 2.0;
    let mut seen = BTreeSet::new();
    let mut d = Drive {
        nearest_new_m: f64::INFINITY,
        ..Drive::default()
    };
    let mut frames = 0;
    for step in 1..=STEPS {
        let pose = scene.pose_on_route(start_s + step as f64 * 0.05 * EGO_SPEED_MPS);
        scene
            .step(pose, EGO_SPEED_MPS)
            .unwrap_or_else(|e| panic!("step {step}: {e}"));
        let mut everyone = scene.nearby_vehicles(pose.position, 1e6).unwrap();
        everyone.extend(scene.nearby_pedestrians(pose.position, 1e6).unwrap());
        for a in &everyone {
            let distance_m = a.pose.position.distance(pose.position);
            // The first fill (before the first upkeep, at step 10) may start anywhere; later
            // ones beyond view.
            if seen.insert(a.id.clone()) && step > 10 {
                d.nearest_new_m = d.nearest_new_m.min(distance_m);
                d.new += 1;
            }
            // Upkeep runs every 10 steps, after SUMO's step.
            if step % 10 == 0 {
                d.farthest_m = d.farthest_m.max(distance_m - a.length_m / 2.0);
            }
        }
        if step % 5 == 0 {
            frames += 1;
            d.simulated += scene.background_driving().unwrap() as f64;
            d.vehicles_near += scene.nearby_vehicles(pose.position, 100.0).unwrap().len() as f64;
            d.pedestrians_near += scene
                .nearby_pedestrians(pose.position, 100.0)
                .unwrap()
                .len() as f64;
        }
    }
    scene.close().unwrap();
    d.simulated /= frames as f64;
    d.vehicles_near /= frames as f64;
    d.pedestrians_near /= frames as f64;
    d
}

#[test]
fn traffic_around_the_ego_keeps_its_density_with_a_fraction_of_the_fleet() {
    let _lock = sumo_lock();
    // Two seeds' drives, one after the other.
    let both = |radius_m: f64| {
        let (a, b) = (drive(5, radius_m), drive(6, radius_m));
        Drive {
            simulated: (a.simulated + b.simulated) / 2.0,
            vehicles_near: (a.vehicles_near + b.vehicles_near) / 2.0,
            pedestrians_near: (a.pedestrians_near + b.pedestrians_near) / 2.0,
            farthest_m: a.farthest_m.max(b.farthest_m),
            nearest_new_m: a.nearest_new_m.min(b.nearest_new_m),
            new: a.new + b.new,
        }
    };
    let town = both(0.0);
    let around = both(GRID_TOWN_RADIUS_M);
    println!("town-wide {town:?}\naround the ego {around:?}");
    // Everyone lives within the radius (and the margin that keeps a new one from going at once).
    assert!(
        around.farthest_m <= GRID_TOWN_RADIUS_M + REMOVE_MARGIN_M,
        "{around:?}"
    );
    assert!(town.farthest_m > 2.0 * GRID_TOWN_RADIUS_M, "{town:?}");
    // Replacements start beyond the sensors' view (the recorder reads 85 m).
    assert!(around.new > 100, "{around:?}");
    assert!(
        around.nearest_new_m >= CLEAR_OF_EGO_M - FIRST_READ_SLACK_M,
        "{around:?}"
    );
    // SUMO simulates well under the town's fleet, and the ego sees about the same traffic
    // (docs/traffic.md has it over ten seeds).
    assert!(town.simulated > 140.0, "{town:?}");
    assert!(around.simulated < 0.7 * town.simulated, "{around:?}");
    for (near, town_near) in [
        (around.vehicles_near, town.vehicles_near),
        (around.pedestrians_near, town.pedestrians_near),
    ] {
        assert!(
            (near - town_near).abs() <= 0.25 * town_near,
            "within 100 m: {near} around the ego, {town_near} town-wide"
        );
    }
}

#[test]
fn a_traffic_radius_inside_the_sensors_view_is_refused() {
    let _lock = sumo_lock();
    for radius_m in [120.0, -5.0, f64::NAN] {
        let err = TrafficScene::start(&config(5, radius_m)).unwrap_err();
        assert!(matches!(err, TrafficError::BadTrafficRadius(_)), "{err}");
        assert!(
            err.to_string()
                .contains(&format!("traffic radius {radius_m} m")),
            "{err}"
        );
    }
}
