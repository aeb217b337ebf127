//! A whole episode: the ego driven along its route through 150 background vehicles.

use std::collections::BTreeMap;

use mvdata_sim::scene::LightState;
use mvdata_traffic::TrafficScene;

use crate::{scene_config, sumo_lock};

const STEPS: usize = 2000;
const EGO_SPEED_MPS: f64 = 7.0;

#[test]
fn ego_follows_its_route_exactly_while_background_density_holds() {
    let _lock = sumo_lock();
    let route_length_m = STEPS as f64 * 0.05 * EGO_SPEED_MPS + 20.0;
    let mut scene = TrafficScene::start(&scene_config(11, 150, route_length_m)).unwrap();
    assert!(
        scene.route.length_m() >= route_length_m - 1.0,
        "{}",
        scene.route.length_m()
    );
    let start = scene.start_pose();
    let mut worst_error_m: f64 = 0.0;
    let mut widest_m: f64 = 0.0;
    let mut driving = Vec::new();
    let mut light_history: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut route_states = std::collections::BTreeSet::new();
    for step in 1..=STEPS {
        let s = scene.route.points[0].s_m + 4.9017 / 2.0 + step as f64 * 0.05 * EGO_SPEED_MPS;
        let pose = scene.pose_on_route(s);
        scene
            .step(pose, EGO_SPEED_MPS)
            .unwrap_or_else(|e| panic!("step {step}: {e}"));
        // SUMO has the ego as the lane-aligned box that covers it: at its lane's heading, `a`
        // off ours while the route changes lanes, with the box's front, so SUMO's centre (its
        // front less half the ego's length) is (L (cos a - 1) + W sin a) / 2 ahead of ours
        // along the lane. Aligned with its lane, SUMO's ego is ours exactly.
        let in_sumo = scene.ego_in_sumo().unwrap();
        let a = mvdata_sim::geometry::wrap_angle(in_sumo.yaw_rad - pose.yaw_rad).abs();
        let (length_m, width_m) = (crate::MKZ.length_m, crate::MKZ.width_m);
        let ahead_m = (length_m * (a.cos() - 1.0) + width_m * a.sin()) / 2.0;
        let error_m = in_sumo.position.distance(pose.position);
        assert!(
            (error_m - ahead_m.abs()).abs() < 0.005,
            "step {step}: SUMO's ego is {error_m} m from ours at {a} rad, not {ahead_m} m"
        );
        assert!(a < 0.2, "step {step}: SUMO's ego is {a} rad off ours");
        worst_error_m = worst_error_m.max(error_m - ahead_m.abs());
        // On its route the ego is at most a lane change's or a junction corner's angle off its
        // lane: SUMO has it as much wider as the lane-aligned box that covers it.
        let width_m = scene.ego_width_in_sumo_m();
        assert!(
            (crate::MKZ.width_m..=crate::MKZ.width_m + crate::MKZ.length_m * 0.3)
                .contains(&width_m),
            "step {step}: SUMO has the ego {width_m} m wide"
        );
        widest_m = widest_m.max(width_m);
        if step % 50 == 0 {
            driving.push(scene.background_driving().unwrap());
            for (id, state) in scene.traffic_light_states().unwrap() {
                light_history.entry(id).or_default().push(state);
            }
            for s in scene.route_signal_states().unwrap() {
                route_states.insert(format!("{:?}", s.state));
            }
        }
    }
    assert!(
        worst_error_m < 0.005,
        "SUMO's ego is {worst_error_m} m from the covering box's place"
    );
    // The route changes lanes: SUMO had the ego wider then.
    assert!(
        widest_m > crate::MKZ.width_m + 0.05,
        "SUMO never had the ego wider than it is ({widest_m} m)"
    );
    assert!(scene.pose_on_route(0.0).position.distance(start.position) < 4.0);

    // Density holds: after the first 10 s every sample has at least 90 % of the fleet driving.
    let settled = &driving[4..];
    let min = *settled.iter().min().unwrap();
    assert!(
        min >= 135,
        "background dropped to {min} of 150: {driving:?}"
    );
    assert_eq!(scene.background_alive(), 150);
    // Vehicles that finished were replaced.
    assert!(
        scene.background_spawned() > 150,
        "{}",
        scene.background_spawned()
    );

    // 16 lights; every state is a valid signal string of constant length that changes in 100 s.
    assert_eq!(light_history.len(), 16);
    for (id, states) in &light_history {
        let len = states[0].len();
        assert!(len > 0);
        for s in states {
            assert_eq!(s.len(), len, "{id}");
            assert!(s.chars().all(|c| "rRyYgGsuoO".contains(c)), "{id}: {s}");
        }
        assert!(
            states.iter().any(|s| *s != states[0]),
            "{id} never changed: {states:?}"
        );
    }
    // The route passes signalised junctions and sees them in more than one state.
    assert!(!scene.route.signals.is_empty());
    assert!(route_states.len() >= 2, "{route_states:?}");
    assert!(!route_states.contains(&format!("{:?}", LightState::Off)));

    // Nearby vehicles: sorted, within the radius, never the ego, boxes from the catalogue.
    let ego = scene.ego_in_sumo().unwrap();
    let near = scene.nearby_vehicles(ego.position, 60.0).unwrap();
    assert!(!near.is_empty());
    let catalogue: Vec<&str> = mvdata_schemas::catalogue()
        .iter()
        .map(|p| p.id.as_str())
        .collect();
    for v in &near {
        assert!(v.pose.position.distance(ego.position) <= 60.0);
        assert_ne!(v.id, "ego");
        assert!(catalogue.contains(&v.type_id.as_str()), "{}", v.type_id);
        let profile = mvdata_schemas::catalogue()
            .iter()
            .find(|p| p.id == v.type_id)
            .unwrap();
        assert_eq!(v.length_m, profile.extent.length_m);
        assert_eq!(v.width_m, profile.extent.width_m);
    }
    assert!(near.windows(2).all(|w| w[0].id < w[1].id));
    scene.close().unwrap();
}

/// A checksum of every vehicle's position over a run.
fn trajectory_checksum(seed: u64) -> (u64, usize) {
    let _lock = sumo_lock();
    let mut scene = TrafficScene::start(&scene_config(seed, 60, 400.0)).unwrap();
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut samples = 0;
    for step in 1..=300 {
        let pose = scene.pose_on_route(3.0 + step as f64 * 0.3);
        scene.step(pose, 6.0).unwrap();
        let center = scene.ego_in_sumo().unwrap().position;
        for v in scene.nearby_vehicles(center, 1000.0).unwrap() {
            for x in [v.pose.position.x, v.pose.position.y, v.speed_mps] {
                hash = (hash ^ x.to_bits()).wrapping_mul(0x1000_0000_01b3);
            }
            samples += 1;
        }
    }
    scene.close().unwrap();
    (hash, samples)
}

#[test]
fn same_seed_same_trajectories_other_seed_other_trajectories() {
    let a = trajectory_checksum(5);
    let b = trajectory_checksum(5);
    let c = trajectory_checksum(6);
    assert!(a.1 > 1000, "too few samples: {}", a.1);
    assert_eq!(a, b);
    assert_ne!(a.0, c.0);
}

/// The benchmarks' bare step (`TrafficScene::bare_step`) keeps the fleet at its size, as an
/// episode does; SUMO stepped alone lets it shrink as trips end (the bare step then measured
/// a smaller fleet than the one it is named for).
#[test]
fn the_bare_step_keeps_the_fleet_that_sumo_alone_lets_shrink() {
    const FLEET: usize = 60;
    const BARE_STEPS: usize = 1600;
    let _lock = sumo_lock();
    let fleet_over = |bare: bool| {
        let mut scene = TrafficScene::start(&scene_config(11, FLEET, 300.0)).unwrap();
        let mut driving = Vec::new();
        for step in 1..=BARE_STEPS {
            if bare {
                scene.bare_step().unwrap();
            } else {
                scene.sumo().step().unwrap();
            }
            if step % 100 == 0 {
                driving.push(scene.background_driving().unwrap());
            }
        }
        scene.close().unwrap();
        driving
    };
    let alone = fleet_over(false);
    let kept = fleet_over(true);
    // After the first 10 s every sample of the bare step has at least 90 % of the fleet.
    assert!(
        kept[2..].iter().all(|&n| n >= FLEET * 9 / 10),
        "the bare step's fleet: {kept:?}"
    );
    assert!(
        *alone.last().unwrap() < FLEET * 8 / 10,
        "SUMO alone kept its fleet ({alone:?}): the bare step's upkeep is not what keeps it"
    );
}
