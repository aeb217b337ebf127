//! The expert on a canonical straight road without traffic: how far it launches in 2 s from
//! rest, and how far before a red light's stop line it starts braking from 5 m/s. These are
//! the expert's measured figures a physics-conditioned model's predictions are ranked against
//! (docs/baselines.md), together with what the profile alone predicts (`oracle`).

use serde::Serialize;

use mvdata_schemas::VehicleProfile;

use crate::capability::Capability;
use crate::driver::{Driver, Observation};
use crate::dynamics::Vehicle;
use crate::expert::{Expert, ExpertRules, cruise_cap_mps, normal_decel_mps2};
use crate::geometry::Vec2;
use crate::road_map::SignalRef;
use crate::route::{EgoRoute, RoadOption, RoutePoint};
use crate::route_tracker::RouteTracker;
use crate::scene::{LightState, RouteSignalState};

/// The canonical road's speed limit, m/s (50 km/h).
pub const LIMIT_MPS: f64 = 13.89;
/// The launch is measured over this time, s (the label horizon).
pub const LAUNCH_S: f64 = 2.0;
/// The approach to the red light is held at this speed, m/s (the fire truck's cruise cap).
pub const APPROACH_MPS: f64 = 5.0;
/// Braking has begun once the planned speed is below this share of the approach speed.
const ONSET_SHARE: f64 = 0.95;

/// The expert's figures on the canonical road.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Probe {
    /// Distance covered in `LAUNCH_S` from rest, m.
    pub launch_2s_m: f64,
    /// From the front bumper to the stop line when braking for the red light begins, m.
    pub braking_onset_m: f64,
}

/// What the profile alone predicts of the expert's driving (a capability oracle's inputs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Oracle {
    /// The best 1 s launch at the controller's throttle cap, m/s².
    pub launch_mps2: f64,
    /// The deceleration the expert plans ordinary stops with, m/s².
    pub brake_mps2: f64,
    /// The speed the expert never exceeds (it can still stop or clear a yellow), m/s.
    pub cruise_cap_mps: f64,
    /// Smallest turning radius of the rear axle, m.
    pub turn_radius_m: f64,
}

impl Oracle {
    pub fn of(profile: &VehicleProfile) -> Oracle {
        let c = Capability::of(profile);
        Oracle {
            launch_mps2: c.launch_at_cap_mps2,
            brake_mps2: normal_decel_mps2(&c),
            cruise_cap_mps: cruise_cap_mps(&c),
            turn_radius_m: c.min_turn_radius_m,
        }
    }
}

/// A straight route along +x, `length_m` long, 1 m apart, at `limit_mps`.
pub fn straight_route(length_m: usize, limit_mps: f64) -> EgoRoute {
    EgoRoute {
        edges: vec!["probe".into()],
        points: (0..=length_m)
            .map(|i| RoutePoint {
                position: Vec2::new(i as f64, 0.0),
                yaw_rad: 0.0,
                s_m: i as f64,
                lane_id: "probe_0".into(),
                lane_width_m: 3.5,
                speed_limit_mps: limit_mps,
                option: RoadOption::LaneFollow,
                in_junction: false,
            })
            .collect(),
        signals: vec![],
        left_turns: 0,
        right_turns: 0,
    }
}

/// Drives the expert on `route` from `start_x_m` at `speed_mps` with `signals`; `stop` ends
/// the run (given the step, the front bumper's x and the plan's target speed).
fn drive(
    profile: &VehicleProfile,
    route: &EgoRoute,
    rules: ExpertRules,
    start_x_m: f64,
    speed_mps: f64,
    signals: &[RouteSignalState],
    mut stop: impl FnMut(u64, f64, f64) -> bool,
) {
    let mut vehicle = Vehicle::new(profile, Vec2::new(start_x_m, 0.0), 0.0);
    vehicle.set_speed(speed_mps);
    let mut expert = Expert::new(profile, route, rules);
    let mut tracker = RouteTracker::new();
    let half_length = profile.extent.length_m / 2.0;
    for step in 0..(60.0 / crate::STEP_LENGTH_S) as u64 {
        let state = vehicle.state();
        let progress = tracker.update(route, state.position_m);
        let obs = Observation {
            step,
            time_s: step as f64 * crate::STEP_LENGTH_S,
            state: &state,
            route,
            progress,
            nearby: &[],
            signals,
            lights: None,
        };
        let Ok((control, plan)) = expert.drive(&obs) else {
            return;
        };
        if stop(
            step,
            state.position_m.x + half_length,
            plan.target_speed_mps,
        ) {
            return;
        }
        vehicle.step(control, crate::STEP_LENGTH_S);
    }
}

/// The expert's figures for a profile.
pub fn probe(profile: &VehicleProfile) -> Probe {
    let route = straight_route(400, LIMIT_MPS);
    let start_x = 10.0;
    let mut launch_2s_m = 0.0;
    let launch_steps = (LAUNCH_S / crate::STEP_LENGTH_S).round() as u64;
    drive(
        profile,
        &route,
        ExpertRules::default(),
        start_x,
        0.0,
        &[],
        |step, front_x, _| {
            launch_2s_m = front_x - profile.extent.length_m / 2.0 - start_x;
            step >= launch_steps
        },
    );
    let stop_s_m = 150.0;
    let red = [RouteSignalState {
        signal: SignalRef {
            tls_id: "probe".into(),
            link_index: 0,
        },
        stop_s_m,
        state: LightState::Red,
    }];
    let rules = ExpertRules {
        max_cruise_mps: Some(APPROACH_MPS),
        ..ExpertRules::default()
    };
    let mut braking_onset_m = f64::NAN;
    drive(
        profile,
        &route,
        rules,
        start_x,
        APPROACH_MPS,
        &red,
        |_, front_x, target_mps| {
            braking_onset_m = stop_s_m - front_x;
            target_mps < ONSET_SHARE * APPROACH_MPS
        },
    );
    Probe {
        launch_2s_m,
        braking_onset_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(id: &str) -> &'static VehicleProfile {
        mvdata_schemas::catalogue_vehicle(id).unwrap()
    }

    #[test]
    fn weak_brakes_start_braking_earlier_and_weak_engines_launch_shorter() {
        let truck = probe(get("vehicle.carlamotors.firetruck"));
        let car = probe(get("vehicle.lincoln.mkz_2017"));
        let prius = probe(get("vehicle.toyota.prius"));
        // The firetruck's brakes give about 1 m/s²: it brakes from 5 m/s about 12 m out, the
        // Lincoln about 4 m plus the margins.
        assert!(
            truck.braking_onset_m > car.braking_onset_m + 5.0,
            "{truck:?} {car:?}"
        );
        assert!(
            car.braking_onset_m > 1.0 && car.braking_onset_m < 10.0,
            "{car:?}"
        );
        assert!(
            car.launch_2s_m > prius.launch_2s_m + 1.0,
            "{car:?} {prius:?}"
        );
        assert!(car.launch_2s_m > 2.0 && car.launch_2s_m < 15.0, "{car:?}");
        let oracle = Oracle::of(get("vehicle.carlamotors.firetruck"));
        assert!(
            oracle.brake_mps2 < 1.1 && oracle.cruise_cap_mps < 6.0,
            "{oracle:?}"
        );
    }
}
