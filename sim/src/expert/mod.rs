//! The rule-based expert autopilot. It plans within what its vehicle can do and commands
//! normalised pedals through a fixed speed controller (the same gains for every vehicle), so
//! the motion that results is the vehicle's own.
//!
//! - Lateral: pure pursuit from the rear axle (so the wheelbase sets the geometry: a longer
//!   vehicle's body swings wider through a turn).
//! - Speeds: the road's speed limit, the curvature ahead at a share of the vehicle's lateral
//!   limit (tyres with load transfer, or rollover), a junction cap and red lights; each
//!   constraint ahead is met by braking at the vehicle's own normal deceleration (a fixed share
//!   of its brakes, within its tyres), starting no earlier than needed, so weak brakes brake
//!   earlier.
//! - Leaders: IDM with the vehicle's acceleration at its speed and its normal deceleration.
//! - Hazards: nearby vehicles and pedestrians (with a berth around them) forecast a few
//!   seconds ahead (as the TransFuser++ expert) against the ego rolled out with its own
//!   acceleration and steering, so a slow vehicle waits for longer gaps and the forecast sweeps
//!   where its body goes. Vehicles are forecast along their lanes (round a turn they are in).
//! - Lane changes: the route's changes wait for a gap in the lane they go into.

mod hazards;
mod lane_change;
mod lateral;
mod speed;

use std::collections::BTreeMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use mvdata_schemas::VehicleProfile;

use crate::capability::Capability;
use crate::controller::SpeedController;
use crate::driver::{DriveError, Driver, Observation, Plan};
use crate::dynamics::{Control, VehicleParams};
use crate::geometry::Vec2;
use crate::road_map::RoadMap;
use crate::route::EgoRoute;

use crate::lane_paths::LanePaths;
use lane_change::{LaneChangeWatch, UPSTREAM_WATCH_M, lane_changes, watch_of_lane_changes};
use speed::{IDM_TARGET_S, curvatures_per_m, curve_speeds};

/// Points of the plan (the path ahead at the route spacing, with planned speeds).
pub const PLAN_POINTS: usize = 20;
/// Speed through junctions, m/s (TransFuser++'s expert uses 5).
const JUNCTION_SPEED_MPS: f64 = 6.0;
/// Slower than this, a road user stands, m/s.
const STANDING_MPS: f64 = 0.5;
/// Assumed yellow phase when deciding whether a vehicle can stop for yellow lights, s.
const ASSUMED_YELLOW_S: f64 = 3.0;
/// Share of the lateral limit the expert plans turns with.
const LATERAL_SHARE: f64 = 0.4;
/// Normal braking: this share of the brakes' force (a fixed pedal), within this share of the
/// tyre limit; brakes too weak to give `MIN_STOP_DECEL_MPS2` there are pressed harder, up to
/// `WEAK_BRAKE_SHARE` of their force.
const NORMAL_BRAKE_SHARE: f64 = 0.4;
const NORMAL_TYRE_SHARE: f64 = 0.7;
const MIN_STOP_DECEL_MPS2: f64 = 1.0;
const WEAK_BRAKE_SHARE: f64 = 0.8;
/// Yellow lights are stopped for when this share of the strongest deceleration suffices.
const YELLOW_STOP_SHARE: f64 = 0.8;

/// What the expert may ignore (scripted drivers in tests turn rules off).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExpertRules {
    pub obey_lights: bool,
    pub avoid_vehicles: bool,
    /// An upper bound on the cruise speed, m/s.
    pub max_cruise_mps: Option<f64>,
}

impl Default for ExpertRules {
    fn default() -> Self {
        ExpertRules {
            obey_lights: true,
            avoid_vehicles: true,
            max_cruise_mps: None,
        }
    }
}

/// The expert for one vehicle.
#[derive(Debug, Clone)]
pub struct Expert {
    profile: VehicleProfile,
    params: VehicleParams,
    capability: Capability,
    rules: ExpertRules,
    /// Curvature-limited speed per route point.
    curve_speed_mps: Vec<f64>,
    /// The route's curvature at each of its points, 1/m.
    curvature_per_m: Vec<f64>,
    lateral_accel_mps2: f64,
    stop_decel_mps2: f64,
    cruise_cap_mps: f64,
    /// Signals (by stop arc length) the expert committed to pass on yellow.
    committed: Vec<f64>,
    /// Signals (by stop arc length) the expert decided to stop for on yellow: it keeps
    /// stopping while its full brakes can still make the line (braking lags the plan, and a
    /// vehicle whose normal deceleration is its yellow limit would otherwise change its mind
    /// near the line and run the red).
    stopping: Vec<f64>,
    controller: SpeedController,
    /// What each lane change watches, by its target lane (from the road map; empty without
    /// one).
    watch: BTreeMap<String, LaneChangeWatch>,
    /// The centre-line of the lane each lane change leaves, by lane id (from the road map;
    /// empty without one).
    entry_lanes: BTreeMap<String, Vec<Vec2>>,
    /// The lanes other vehicles are forecast along (from the road map; empty without one:
    /// then they are forecast straight on along their headings).
    lane_paths: Arc<LanePaths>,
}

/// The deceleration a vehicle brakes with for ordinary stops, m/s²: a fixed share of its
/// brakes within a share of its tyres, pressed harder (up to `WEAK_BRAKE_SHARE`) when that
/// gives less than `MIN_STOP_DECEL_MPS2`.
pub fn normal_decel_mps2(capability: &Capability) -> f64 {
    let normal = (NORMAL_BRAKE_SHARE * capability.brake_mps2)
        .min(NORMAL_TYRE_SHARE * capability.tyre_limit_mps2);
    normal.max(MIN_STOP_DECEL_MPS2.min(WEAK_BRAKE_SHARE * capability.max_decel_mps2))
}

/// The speed the expert never exceeds, m/s: slow enough that a light turning yellow can always
/// be either stopped for or cleared.
pub fn cruise_cap_mps(capability: &Capability) -> f64 {
    2.0 * YELLOW_STOP_SHARE * capability.max_decel_mps2 * ASSUMED_YELLOW_S
}

impl Expert {
    pub fn new(profile: &VehicleProfile, route: &EgoRoute, rules: ExpertRules) -> Expert {
        let params = VehicleParams::from_profile(profile);
        let capability = Capability::of(profile);
        let lateral_accel_mps2 = LATERAL_SHARE * capability.lateral_mps2;
        let stop_decel_mps2 = normal_decel_mps2(&capability);
        let cruise_cap_mps = cruise_cap_mps(&capability);
        let curvature_per_m = curvatures_per_m(route);
        let curve_speed_mps = curve_speeds(&curvature_per_m, lateral_accel_mps2);
        Expert {
            profile: profile.clone(),
            params,
            capability,
            rules,
            curve_speed_mps,
            curvature_per_m,
            lateral_accel_mps2,
            stop_decel_mps2,
            cruise_cap_mps,
            committed: Vec::new(),
            stopping: Vec::new(),
            controller: SpeedController::new(),
            watch: BTreeMap::new(),
            entry_lanes: BTreeMap::new(),
            lane_paths: Arc::default(),
        }
    }

    /// The expert on the road map its route was planned on: its lane changes then also wait
    /// for vehicles coming from behind on the lanes that lead into their target lanes, not
    /// only for those already in them.
    pub fn on_road_map(
        profile: &VehicleProfile,
        route: &EgoRoute,
        map: &RoadMap,
        rules: ExpertRules,
    ) -> Expert {
        let entry_lanes = lane_changes(route)
            .into_iter()
            .filter_map(|(lane_id, _)| {
                map.lane(lane_id)
                    .map(|lane| (lane_id.to_owned(), lane.shape.clone()))
            })
            .collect();
        Expert {
            watch: watch_of_lane_changes(route, map, UPSTREAM_WATCH_M),
            entry_lanes,
            lane_paths: Arc::new(LanePaths::of(map)),
            ..Expert::new(profile, route, rules)
        }
    }

    /// The lateral-acceleration limit the expert plans turns with, m/s².
    pub fn lateral_accel_limit_mps2(&self) -> f64 {
        self.lateral_accel_mps2
    }

    /// The deceleration the expert plans ordinary stops with, m/s².
    pub fn stop_decel_mps2(&self) -> f64 {
        self.stop_decel_mps2
    }

    pub(super) fn cruise_at(&self, route: &EgoRoute, i: usize) -> f64 {
        let p = &route.points[i];
        let mut v = p
            .speed_limit_mps
            .min(self.cruise_cap_mps)
            .min(self.curve_speed_mps[i]);
        if p.in_junction {
            v = v.min(JUNCTION_SPEED_MPS);
        }
        if let Some(cap) = self.rules.max_cruise_mps {
            v = v.min(cap);
        }
        v
    }
}

impl Driver for Expert {
    fn drive(&mut self, obs: &Observation<'_>) -> Result<(Control, Plan), DriveError> {
        const DT_S: f64 = crate::STEP_LENGTH_S;
        let v = obs.state.speed_mps();
        let (steer, aim_point) = self.steer(obs);
        let point = &obs.route.points[obs.progress.index];
        let cruise = self.cruise_at(obs.route, obs.progress.index);
        let (path, mut target_speed, hazards) = self.speed_plan(obs);
        let light_hazard = hazards.light;
        let mut leader = None;
        // Holding for a gap before a lane change is a vehicle hazard.
        let mut vehicle_hazard = hazards.lane_change;
        let mut blocker = None;
        if self.rules.avoid_vehicles {
            if let Some((a, id)) = self.follow_leader(obs, cruise) {
                target_speed = target_speed.min((v + a * IDM_TARGET_S).max(0.0));
                leader = Some(id);
            }
            // Near junctions, look further ahead.
            let near_junction = obs.route.points[obs.progress.index..]
                .iter()
                .take(12)
                .any(|p| p.in_junction);
            if let Some(met) = self.forecast_collision(obs, near_junction, cruise) {
                vehicle_hazard = true;
                target_speed = 0.0;
                blocker = Some(met);
            }
        }
        let walker = self
            .rules
            .avoid_vehicles
            .then(|| self.pedestrian_in_path(obs))
            .flatten();
        if self.rules.avoid_vehicles && self.passes_a_standing_person(obs) {
            target_speed = target_speed.min(hazards::PASSING_SPEED_MPS);
        }
        let walker_hazard = walker.is_some();
        if walker_hazard {
            target_speed = 0.0;
            blocker = walker;
        }
        let pedals = self.controller.control(target_speed, v, DT_S);
        let control = Control {
            throttle: pedals.throttle,
            steer,
            brake: pedals.brake,
        };
        let plan = Plan {
            path,
            target_speed_mps: target_speed,
            aim_point,
            command: point.option,
            in_junction: point.in_junction,
            vehicle_hazard,
            light_hazard,
            walker_hazard,
            leader,
            blocker,
            policy: None,
        };
        Ok((control, plan))
    }
}
