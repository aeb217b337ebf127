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
//!   where its body goes.
//! - Lane changes: the route's changes wait for a gap in the lane they go into.
//! - The target speed goes to `controller::SpeedController` (throttle capped at 0.75).

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::Pose2;
use crate::creep::CreepState;
use crate::geometry::{Vec2, signed_offset_from_polyline, wrap_angle};
use crate::road_map::{LaneKind, RoadMap};
use crate::route::{EgoRoute, LANE_CHANGE_BLEND_START, RoadOption, RoutePoint};
use crate::scene::{ActorKind, LightState, NearbyActor, RouteSignalState};
use mvdata_schemas::VehicleProfile;

use crate::boxes::OrientedBox;
use crate::capability::Capability;
use crate::controller::SpeedController;
use crate::dynamics::{Control, VehicleParams, VehicleState};
use crate::route_tracker::{RouteProgress, project};

/// Gap acceptance of a lane change: a clear gap of this, plus the vehicle behind's headway,
/// plus what it closes in `LANE_CHANGE_CLOSING_S` (ahead: what the ego closes).
const LANE_CHANGE_MIN_GAP_M: f64 = 3.0;
const LANE_CHANGE_HEADWAY_S: f64 = 1.0;
const LANE_CHANGE_CLOSING_S: f64 = 2.0;
/// A vehicle behind that stands (slower than `STANDING_MPS`) this far or more from the ego's
/// rear needs no more gap: it waits for the ego, which would otherwise wait for it (a queue on
/// a roundabout's ring). SUMO's drivers stand 2.5 m (their minGap) behind what they wait for.
const LANE_CHANGE_MIN_GAP_STANDING_M: f64 = 2.0;
const STANDING_MPS: f64 = 0.5;
/// How far upstream of a lane change's target lane the vehicles behind are watched (through
/// the lanes and junction lanes that lead into it), m: a highway's cars behind a ramp that
/// merges into it are still on the edge before.
const UPSTREAM_WATCH_M: f64 = 150.0;
/// ... and heading within this of the ego's heading, rad (a vehicle that waits at a side road
/// into a roundabout's lane is not coming) ...
const UPSTREAM_HEADING_RAD: f64 = 0.6;
/// ... or within this while it moves at `UPSTREAM_MOVING_MPS` or more: on a roundabout the
/// vehicle 20 m behind comes round the curve, 0.8 rad off the ego's heading.
const UPSTREAM_MOVING_HEADING_RAD: f64 = 1.2;
const UPSTREAM_MOVING_MPS: f64 = 2.0;
/// A lane change is committed once the ego's side is within this of the boundary of its
/// lane (toward the lane it changes into), m.
const LANE_CHANGE_COMMIT_MARGIN_M: f64 = 0.1;
/// What the speed plan stops for.
struct Hazards {
    /// A red light, or a yellow one it can stop for.
    light: bool,
    /// The lane of the route's next lane change has no gap for the ego.
    lane_change: bool,
}

/// Points of the plan (the path ahead at the route spacing, with planned speeds).
pub const PLAN_POINTS: usize = 20;
/// Speed through junctions, m/s (TransFuser++'s expert uses 5).
const JUNCTION_SPEED_MPS: f64 = 6.0;
/// The speed from which a vehicle braking at `decel_mps2` reaches `v_end` in `d_m`.
fn braking_curve(v_end: f64, d_m: f64, decel_mps2: f64) -> f64 {
    (v_end * v_end + 2.0 * decel_mps2 * d_m.max(0.0)).sqrt()
}

/// Assumed yellow phase when deciding whether a vehicle can stop for yellow lights, s.
const ASSUMED_YELLOW_S: f64 = 3.0;
/// Margin between the front bumper and the stop line when stopping, m.
const STOP_MARGIN_M: f64 = 1.0;
/// IDM: minimum gap (PDM-Lite's 4 m) and time headway.
const IDM_MIN_GAP_M: f64 = 4.0;
const IDM_HEADWAY_S: f64 = 1.0;
/// IDM's acceleration becomes the target speed this far ahead in time, s.
const IDM_TARGET_S: f64 = 0.3;
/// Forecast horizons (TransFuser++: 4 s in junctions, 1 s elsewhere) and their sampling.
const FORECAST_JUNCTION_S: f64 = 4.0;
const FORECAST_ROAD_S: f64 = 1.5;
/// The forecast reaches at least this beyond the time the vehicle needs to stop, s.
const FORECAST_STOP_MARGIN_S: f64 = 0.5;
const FORECAST_STEP_S: f64 = 0.25;
/// Vehicles this near are forecast (TransFuser++: 30 m); near junctions, as far as a vehicle at
/// the junction speed limit covers in the horizon (cross traffic at 14 m/s for 4 s).
const FORECAST_RADIUS_M: f64 = 30.0;
const FORECAST_JUNCTION_RADIUS_M: f64 = 60.0;
/// The forecast's ego box is this much wider than the body.
const FORECAST_WIDTH_FACTOR: f64 = 1.1;
/// A pedestrian is forecast with this berth on every side, m: a person may turn or step
/// aside at any moment, and a driver passes them wide.
const FORECAST_PEDESTRIAN_MARGIN_M: f64 = 0.75;
/// A pedestrian in the ego's path is a hazard this far beyond its stopping distance, m.
const PATH_PEDESTRIAN_AHEAD_M: f64 = 6.0;
/// Margin ahead of the ego's front bumper in the forecast's first (current) box, m.
const FORECAST_FRONT_MARGIN_M: f64 = 1.0;
/// Other vehicles are forecast accelerating up to this speed (a 50 km/h street's; one already
/// faster keeps its speed), m/s.
const FORECAST_MAX_SPEED_MPS: f64 = 14.0;
/// The ego is forecast moving at least this fast, m/s.
const FORECAST_MIN_SPEED_MPS: f64 = 2.0;
/// The target speed is the planned speed where the vehicle will be this much later (the
/// controller's lead), s.
const CONTROL_PREVIEW_S: f64 = 0.5;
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

/// What a driver sees each step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// The 20 Hz step and its time, s.
    pub step: u64,
    pub time_s: f64,
    pub state: &'a VehicleState,
    pub route: &'a EgoRoute,
    pub progress: RouteProgress,
    pub nearby: &'a [NearbyActor],
    pub signals: &'a [RouteSignalState],
    /// Every traffic light's SUMO state string by id, when the driver asked for them
    /// ([`Driver::wants_lights`]; sensors draw the lamps).
    pub lights: Option<&'a BTreeMap<String, String>>,
}

/// One point of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanPoint {
    pub position: Vec2,
    pub speed_mps: f64,
}

/// The expert's plan for this step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub path: Vec<PlanPoint>,
    pub target_speed_mps: f64,
    /// The pure-pursuit aim point.
    pub aim_point: Vec2,
    pub command: RoadOption,
    pub in_junction: bool,
    pub vehicle_hazard: bool,
    pub light_hazard: bool,
    /// A pedestrian stands or walks in the ego's path ahead: it stops short of them.
    #[serde(default)]
    pub walker_hazard: bool,
    /// Id of the leader the gap is kept to, if any.
    pub leader: Option<String>,
    /// What a learned policy answered, when one drives (`/policy/action`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy: Option<PolicyStep>,
}

/// A learned policy's answer as the step used it (ego frame of this step).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyStep {
    /// The policy was asked at this step (else its last answer is held).
    pub fresh: bool,
    pub waypoints_ego_m: Vec<Vec2>,
    pub target_speed_mps: Option<f64>,
    /// Controls the policy gave itself, instead of the waypoint controller's.
    pub control: Option<Control>,
    pub desired_speed_mps: f64,
    pub aim_ego_m: Vec2,
    /// What TransFuser++'s restart after standing did ([`crate::creep`]).
    pub creep: CreepState,
}

/// Why a driver could not choose a control (a learned policy that failed).
pub type DriveError = Box<dyn std::error::Error + Send + Sync>;

/// Anything that drives the ego: the expert, a learned policy, or a scripted driver in a test.
pub trait Driver {
    /// Whether `drive` at `step` needs every traffic light's state ([`Observation::lights`]):
    /// a driver with sensors does; the expert reads only its route's signals.
    fn wants_lights(&self, _step: u64) -> bool {
        false
    }

    fn drive(&mut self, obs: &Observation<'_>) -> Result<(Control, Plan), DriveError>;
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
}

/// The deceleration a vehicle brakes with for ordinary stops, m/s²: a fixed share of its
/// brakes within a share of its tyres, pressed harder (up to `WEAK_BRAKE_SHARE`) when that
/// gives less than `MIN_STOP_DECEL_MPS2`.
pub fn normal_decel_mps2(capability: &Capability) -> f64 {
    let normal = (NORMAL_BRAKE_SHARE * capability.brake_mps2)
        .min(NORMAL_TYRE_SHARE * capability.tyre_limit_mps2);
    normal.max(MIN_STOP_DECEL_MPS2.min(WEAK_BRAKE_SHARE * capability.max_decel_mps2))
}

impl Expert {
    pub fn new(profile: &VehicleProfile, route: &EgoRoute, rules: ExpertRules) -> Expert {
        let params = VehicleParams::from_profile(profile);
        let capability = Capability::of(profile);
        let lateral_accel_mps2 = LATERAL_SHARE * capability.lateral_mps2;
        let stop_decel_mps2 = normal_decel_mps2(&capability);
        // Slow enough that a light turning yellow can always be either stopped for or cleared.
        let cruise_cap_mps = 2.0 * YELLOW_STOP_SHARE * capability.max_decel_mps2 * ASSUMED_YELLOW_S;
        let curve_speed_mps = curve_speeds(route, lateral_accel_mps2);
        Expert {
            profile: profile.clone(),
            params,
            capability,
            rules,
            curve_speed_mps,
            lateral_accel_mps2,
            stop_decel_mps2,
            cruise_cap_mps,
            committed: Vec::new(),
            stopping: Vec::new(),
            controller: SpeedController::new(),
            watch: BTreeMap::new(),
            entry_lanes: BTreeMap::new(),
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

    fn cruise_at(&self, route: &EgoRoute, i: usize) -> f64 {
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

    /// Pure pursuit from the rear axle: steer in [-1, 1] and the aim point.
    fn steer(&self, obs: &Observation<'_>) -> (f64, Vec2) {
        let s = obs.state;
        let position = s.position_m;
        let (steer, aim, _) = self.pursuit(
            obs.route,
            position,
            s.yaw_rad,
            s.speed_mps(),
            obs.progress.index,
        );
        (steer, aim)
    }

    /// Pure pursuit from the rear axle of a box centre at `position` heading `yaw_rad` at
    /// `speed_mps`, near route point `around`: the steer in [-1, 1], the aim point and the rear
    /// axle's route index.
    fn pursuit(
        &self,
        route: &EgoRoute,
        position: Vec2,
        yaw_rad: f64,
        speed_mps: f64,
        around: usize,
    ) -> (f64, Vec2, usize) {
        let heading = Vec2::from_heading(yaw_rad);
        let wheelbase = self.params.wheelbase_m;
        let rear = position - heading * (wheelbase / 2.0);
        let lookahead = self.lookahead_m(speed_mps);
        let rear_progress = project(route, rear, around, 10.0, 10.0);
        let aim_s = rear_progress.s_m + lookahead;
        let points = &route.points;
        let aim_index = points
            .partition_point(|p| p.s_m < aim_s)
            .min(points.len() - 1);
        let aim = points[aim_index].position;
        let to_aim = aim - rear;
        let alpha = wrap_angle(to_aim.heading() - yaw_rad);
        let distance = to_aim.norm().max(1.0);
        let delta = (2.0 * wheelbase * alpha.sin() / distance).atan();
        let max_angle =
            self.params.max_road_wheel_angle_rad * self.profile.steer_factor_at(speed_mps);
        (
            (delta / max_angle).clamp(-1.0, 1.0),
            aim,
            rear_progress.index,
        )
    }

    /// How far beyond the rear axle pure pursuit aims at a speed, m.
    fn lookahead_m(&self, speed_mps: f64) -> f64 {
        (self.params.wheelbase_m + 1.5).max(4.0) + 0.5 * speed_mps
    }

    /// The ego's box centre poses at the forecast's arc lengths: its own pose rolled out with
    /// the steering it drives by (pure pursuit on a kinematic single track, every 0.5 m at
    /// most), so the forecast sweeps where its body will go, corner cutting and a long
    /// vehicle's wider swing included, not the lane's centre-line.
    fn pose_rollout(&self, obs: &Observation<'_>, rollout_s: &[f64]) -> Vec<Pose2> {
        let wheelbase = self.params.wheelbase_m;
        let mut position = obs.state.position_m;
        let mut yaw = obs.state.yaw_rad;
        let mut index = obs.progress.index;
        let mut s_before = obs.progress.s_m;
        // Not past the route's end: there the episode ends, and pure pursuit, its aim point
        // behind it, would roll the ego round in circles.
        let end_s = obs.route.length_m();
        rollout_s
            .iter()
            .take_while(|&&s| s <= end_s)
            .map(|&s| {
                let ds = (s - s_before).max(0.0);
                s_before = s;
                let speed = ds / FORECAST_STEP_S;
                let pieces = (ds / 0.5).ceil().max(1.0);
                let step = ds / pieces;
                for _ in 0..pieces as usize {
                    let (steer, _, rear_index) =
                        self.pursuit(obs.route, position, yaw, speed, index);
                    index = rear_index;
                    let angle = steer
                        * self.params.max_road_wheel_angle_rad
                        * self.profile.steer_factor_at(speed);
                    // The rear axle moves along the heading; the centre is half a wheelbase ahead.
                    let rear = position - Vec2::from_heading(yaw) * (wheelbase / 2.0)
                        + Vec2::from_heading(yaw) * step;
                    yaw += step * angle.tan() / wheelbase;
                    position = rear + Vec2::from_heading(yaw) * (wheelbase / 2.0);
                }
                Pose2 {
                    position,
                    yaw_rad: yaw,
                }
            })
            .collect()
    }

    /// The speed allowed at distance `d` before a point that must be passed at `v_end`, when
    /// braking at the normal deceleration.
    fn braking_curve(&self, v_end: f64, d_m: f64) -> f64 {
        braking_curve(v_end, d_m, self.stop_decel_mps2)
    }

    /// The speed plan: the planned speed at each plan point, the target speed now (the planned
    /// speed where the vehicle will be after the controller's preview) and the hazards it
    /// stops for.
    fn speed_plan(&mut self, obs: &Observation<'_>) -> (Vec<PlanPoint>, f64, Hazards) {
        let route = obs.route;
        let v = obs.state.speed_mps().max(0.0);
        let here = obs.progress.index;
        let s_here = obs.progress.s_m;
        let preview_m = v * CONTROL_PREVIEW_S;
        let max_decel = self.capability.max_decel_mps2;
        let horizon_m = v * v / (2.0 * self.stop_decel_mps2) + preview_m + 30.0;
        let mut ahead = Vec::new();
        let mut i = here;
        while i < route.points.len() && route.points[i].s_m <= s_here + horizon_m {
            ahead.push((route.points[i].s_m, self.cruise_at(route, i)));
            i += 1;
        }
        // Red and yellow lights: stop with the front bumper before the line.
        let mut light_hazard = false;
        let mut yellow_stop = false;
        let half_length = self.profile.extent.length_m / 2.0;
        let mut stop_s = f64::INFINITY;
        if self.rules.obey_lights {
            for signal in obs.signals {
                let d = signal.stop_s_m - STOP_MARGIN_M - half_length - s_here;
                if signal.stop_s_m < s_here + half_length - 0.5 || d > horizon_m + 20.0 {
                    continue;
                }
                let committed = self
                    .committed
                    .iter()
                    .any(|s| (s - signal.stop_s_m).abs() < 0.5);
                let must_stop = match signal.state {
                    LightState::Red | LightState::RedYellow => !committed,
                    LightState::Yellow => {
                        let needed = v * v / (2.0 * d.max(1e-3));
                        let stopping = self
                            .stopping
                            .iter()
                            .any(|s| (s - signal.stop_s_m).abs() < 0.5);
                        let limit = if stopping { 1.0 } else { YELLOW_STOP_SHARE };
                        let can_stop = d > 0.0 && needed <= limit * max_decel;
                        if !can_stop && !committed {
                            self.committed.push(signal.stop_s_m);
                        }
                        if can_stop && !committed && !stopping {
                            self.stopping.push(signal.stop_s_m);
                        }
                        yellow_stop = can_stop && !committed;
                        yellow_stop
                    }
                    LightState::Green | LightState::Off => false,
                };
                if must_stop {
                    light_hazard = true;
                    stop_s = stop_s.min(s_here + d.max(0.0));
                    break;
                }
            }
        }
        // A lane change into a lane without a gap: hold before the path leaves this lane.
        let hold_s = if self.rules.avoid_vehicles {
            self.lane_change_hold_s(obs, horizon_m)
        } else {
            None
        };
        if let Some(hold_s) = hold_s {
            stop_s = stop_s.min(hold_s.max(s_here));
        }
        // How hard to brake for the stop line. A light that turned yellow is braked for at
        // once, at the deceleration that just makes the line (the fixed speed controller lags
        // the plan, most for weak brakes, whose normal deceleration is near their limit: braking
        // as late as the normal deceleration allows ran reds). Other stops at the normal
        // deceleration, or what a nearer one needs within YELLOW_STOP_SHARE of the brakes.
        let needed = v * v / (2.0 * (stop_s - s_here).max(0.1));
        let stop_decel = if !stop_s.is_finite() {
            self.stop_decel_mps2
        } else if yellow_stop {
            needed.min(max_decel)
        } else {
            needed.clamp(self.stop_decel_mps2, YELLOW_STOP_SHARE * max_decel)
        };
        // The allowed speed at an arc length: every constraint ahead of it, braked for at
        // the normal deceleration, and the stop line.
        let allowed_at = |s: f64| -> f64 {
            let mut speed = ahead
                .iter()
                .filter(|(sj, _)| *sj >= s - 0.5)
                .map(|&(sj, vj)| self.braking_curve(vj, sj - s))
                .fold(f64::INFINITY, f64::min);
            if stop_s.is_finite() {
                speed = if s >= stop_s {
                    0.0
                } else {
                    speed.min(braking_curve(0.0, stop_s - s, stop_decel))
                };
            }
            speed
        };
        let here_cruise = self.cruise_at(route, here);
        let target = here_cruise.min(allowed_at(s_here + preview_m));
        let path = (0..PLAN_POINTS)
            .map(|k| {
                let index = (here + k).min(route.points.len() - 1);
                let p = &route.points[index];
                PlanPoint {
                    position: p.position,
                    speed_mps: self.cruise_at(route, index).min(allowed_at(p.s_m)),
                }
            })
            .collect();
        let hazards = Hazards {
            light: light_hazard,
            lane_change: hold_s.is_some(),
        };
        (path, target, hazards)
    }

    /// Where the ego must wait (its centre's arc length) before the route's next lane change,
    /// when the lane it changes into has no gap for it; `None` when there is no change within
    /// `within_m`, the gap is there, or the ego's body has already reached into that lane (the
    /// change is then committed: the forecast guards it). Until then a gap that closes stops
    /// the ego where it is, still inside its lane.
    fn lane_change_hold_s(&self, obs: &Observation<'_>, within_m: f64) -> Option<f64> {
        let points = &obs.route.points;
        let here = obs.progress.index;
        let is_change = |p: &RoutePoint| {
            matches!(
                p.option,
                RoadOption::ChangeLaneLeft | RoadOption::ChangeLaneRight
            )
        };
        let first = (here..points.len())
            .take_while(|&i| points[i].s_m <= obs.progress.s_m + within_m)
            .find(|&i| is_change(&points[i]))?;
        // The change's piece starts at the edge's start (or before the ego, if it is on it).
        let start = (0..=first)
            .rev()
            .take_while(|&i| is_change(&points[i]))
            .last()?;
        let end = (first..points.len())
            .take_while(|&i| is_change(&points[i]))
            .last()?;
        let target = points[end].lane_id.as_str();
        // The path blends between the lanes from `LANE_CHANGE_BLEND_START` of the edge on; the
        // steering looks a lookahead beyond the rear axle.
        let departure_s =
            points[start].s_m + LANE_CHANGE_BLEND_START * (points[end].s_m - points[start].s_m);
        let wheelbase = self.params.wheelbase_m;
        let hold_s = departure_s - self.lookahead_m(0.0) + wheelbase / 2.0 - 1.0;
        if self.reaches_into_target_lane(obs, start, departure_s, end) {
            return None;
        }
        let v = obs.state.speed_mps().max(0.0);
        let ego_pos = obs.state.position_m;
        let heading = Vec2::from_heading(obs.state.yaw_rad);
        let length = self.profile.extent.length_m;
        let watch = self.watch.get(target);
        // A vehicle on a lane into the target lane counts when it comes from behind the way the
        // ego goes (not one waiting at a side road into a roundabout's lane).
        let in_target_lane = |o: &&NearbyActor| {
            let rel = o.pose.position - ego_pos;
            let behind = rel.x * heading.x + rel.y * heading.y < 0.0;
            let off_heading = wrap_angle(o.pose.yaw_rad - obs.state.yaw_rad).abs();
            let coming = off_heading < UPSTREAM_HEADING_RAD
                || (o.speed_mps >= UPSTREAM_MOVING_MPS
                    && off_heading < UPSTREAM_MOVING_HEADING_RAD);
            o.lane_id == target
                || watch.is_some_and(|w| {
                    w.crossed.contains(&o.lane_id)
                        || (behind && coming && w.upstream.contains(&o.lane_id))
                })
        };
        let blocked = obs.nearby.iter().filter(in_target_lane).any(|o| {
            let rel = o.pose.position - ego_pos;
            let along = rel.x * heading.x + rel.y * heading.y;
            let clear = along.abs() - (length + o.length_m) / 2.0;
            if along < 0.0 && o.speed_mps < STANDING_MPS {
                clear < LANE_CHANGE_MIN_GAP_STANDING_M
            } else if along < 0.0 {
                // Behind: it must not close on the ego before it has merged.
                clear
                    < LANE_CHANGE_MIN_GAP_M
                        + o.speed_mps * LANE_CHANGE_HEADWAY_S
                        + (o.speed_mps - v).max(0.0) * LANE_CHANGE_CLOSING_S
            } else {
                clear < LANE_CHANGE_MIN_GAP_M + (v - o.speed_mps).max(0.0) * LANE_CHANGE_CLOSING_S
            }
        });
        blocked.then_some(hold_s)
    }

    /// Whether the ego, on the lane change whose route points run `start..=end`, has moved
    /// over far enough that its side is at the boundary of the lane it leaves, toward the lane
    /// it changes into: its centre's offset from the entry lane plus half its width. The entry
    /// lane's centre is its centre-line from the road map; without one, the straight line from
    /// the change's start to where its path departs. Not its corners: coming out of a junction
    /// onto a roundabout's ring, a car's front corner reaches over the lane line while it
    /// turns, and the change counted as committed before it had begun, so its gap was never
    /// checked.
    fn reaches_into_target_lane(
        &self,
        obs: &Observation<'_>,
        start: usize,
        departure_s: f64,
        end: usize,
    ) -> bool {
        let points = &obs.route.points;
        if obs.progress.s_m < points[start].s_m {
            return false;
        }
        let a = points[start].position;
        let departure = points[points.partition_point(|p| p.s_m < departure_s).min(end)].position;
        let along = if departure.distance(a) > 1.0 {
            Vec2::from_heading((departure - a).heading())
        } else {
            Vec2::from_heading(points[start].yaw_rad)
        };
        let entry_lane = self.entry_lanes.get(&points[start].lane_id);
        let offset = |p: Vec2| match entry_lane {
            Some(shape) => signed_offset_from_polyline(shape, p).unwrap_or(0.0),
            None => along.x * (p.y - a.y) - along.y * (p.x - a.x),
        };
        let side = offset(points[end].position).signum();
        let reach = side * offset(obs.state.position_m) + self.profile.extent.width_m / 2.0;
        reach > points[start].lane_width_m / 2.0 - LANE_CHANGE_COMMIT_MARGIN_M
    }

    /// IDM toward the leader on the path ahead: the acceleration it allows, and the leader.
    fn follow_leader(&self, obs: &Observation<'_>, cruise: f64) -> Option<(f64, String)> {
        let v = obs.state.speed_mps();
        let route = obs.route;
        let half_length = self.profile.extent.length_m / 2.0;
        let mut best: Option<(f64, &NearbyActor)> = None;
        for other in obs.nearby {
            let on_path = project(route, other.pose.position, obs.progress.index, 0.0, 80.0);
            let ahead = on_path.s_m - obs.progress.s_m;
            if ahead <= 0.0 || on_path.lateral_m > 1.8 {
                continue;
            }
            let path_heading = route.points[on_path.index].yaw_rad;
            if wrap_angle(other.pose.yaw_rad - path_heading).abs() > std::f64::consts::FRAC_PI_4 {
                continue;
            }
            let gap = ahead - half_length - other.length_m / 2.0;
            if best.is_none_or(|(g, _)| gap < g) {
                best = Some((gap, other));
            }
        }
        let (gap, leader) = best?;
        let a_max = self.capability.accel_at(&self.profile, v.max(1.0)).max(0.3);
        let b = self.stop_decel_mps2;
        let dv = v - leader.speed_mps;
        let desired_gap =
            IDM_MIN_GAP_M + (v * IDM_HEADWAY_S + v * dv / (2.0 * (a_max * b).sqrt())).max(0.0);
        let accel = if gap <= 0.5 {
            -self.capability.max_decel_mps2
        } else {
            a_max * (1.0 - (v / cruise.max(0.1)).powi(4) - (desired_gap / gap).powi(2))
        };
        Some((accel, leader.id.clone()))
    }

    /// Whether a pedestrian is in the ego's path within its stopping distance and
    /// [`PATH_PEDESTRIAN_AHEAD_M`] more: on the route ahead of its front (or beside it), and
    /// nearer the route's centre-line than the ego's half width, the pedestrian's and the
    /// forecast's berth. A pedestrian who turns back in the road is not forecast where they
    /// go; while they are on the ego's path, it waits.
    fn pedestrian_in_path(&self, obs: &Observation<'_>) -> bool {
        let v = obs.state.speed_mps().max(0.0);
        let reach_m = v * v / (2.0 * self.stop_decel_mps2)
            + PATH_PEDESTRIAN_AHEAD_M
            + v * crate::STEP_LENGTH_S * 2.0;
        let front_s = obs.progress.s_m + self.profile.extent.length_m / 2.0;
        obs.nearby
            .iter()
            .filter(|o| o.kind == ActorKind::Pedestrian)
            .filter(|o| o.pose.position.distance(obs.state.position_m) <= reach_m + 10.0)
            .any(|o| {
                let at = project(obs.route, o.pose.position, obs.progress.index, 0.0, 80.0);
                let band = self.profile.extent.width_m / 2.0
                    + FORECAST_PEDESTRIAN_MARGIN_M
                    + o.width_m.max(o.length_m) / 2.0;
                at.lateral_m.abs() < band
                    && at.s_m > front_s - self.profile.extent.length_m
                    && at.s_m < front_s + reach_m
            })
    }

    /// Arc lengths the ego reaches at each forecast step, rolled out from its speed (taken as
    /// at least 2 m/s, so a waiting ego sees what it would meet on moving off) with its own
    /// acceleration up to `cruise`.
    fn ego_rollout(&self, obs: &Observation<'_>, steps: usize, cruise: f64) -> Vec<f64> {
        let mut v = obs.state.speed_mps().max(FORECAST_MIN_SPEED_MPS);
        let mut s = obs.progress.s_m;
        let top = cruise.max(FORECAST_MIN_SPEED_MPS);
        (0..steps)
            .map(|_| {
                let a = self.capability.accel_at(&self.profile, v).max(0.0);
                let next = (v + a * FORECAST_STEP_S).min(top.max(v));
                s += 0.5 * (v + next) * FORECAST_STEP_S;
                v = next;
                s
            })
            .collect()
    }

    /// The vehicles to forecast: within `radius_m`, and not behind the ego (vehicles behind
    /// follow it; they are theirs to avoid).
    fn forecast_others<'a>(&self, obs: &Observation<'a>, radius_m: f64) -> Vec<&'a NearbyActor> {
        let ego_pos = obs.state.position_m;
        let heading = Vec2::from_heading(obs.state.yaw_rad);
        let length = self.profile.extent.length_m;
        obs.nearby
            .iter()
            .filter(|o| o.pose.position.distance(ego_pos) <= radius_m)
            .filter(|o| {
                let rel = o.pose.position - ego_pos;
                rel.x * heading.x + rel.y * heading.y > -length / 2.0
            })
            .collect()
    }

    /// Forecasts the ego along its own steering and other vehicles at their current acceleration; true
    /// when a collision is predicted within the horizon. Near a junction a predicted collision that the
    /// ego cannot avoid by stopping (stopped where its brakes leave it, it would be hit, as
    /// when a turn has already taken it into crossing traffic's lane) is no reason to stop: it
    /// drives on and clears the junction, unless its way on runs into a road user that stands.
    fn forecast_collision(&self, obs: &Observation<'_>, in_junction: bool, cruise: f64) -> bool {
        let (horizon, radius) = if in_junction {
            (FORECAST_JUNCTION_S, FORECAST_JUNCTION_RADIUS_M)
        } else {
            (FORECAST_ROAD_S, FORECAST_RADIUS_M)
        };
        // At least as far as the vehicle needs to stop: weak brakes look further ahead.
        let stopping_s = obs.state.speed_mps().max(0.0) / self.capability.max_decel_mps2
            + FORECAST_STOP_MARGIN_S;
        let horizon = horizon.max(stopping_s);
        let others = self.forecast_others(obs, radius);
        if others.is_empty() {
            return false;
        }
        let steps = (horizon / FORECAST_STEP_S) as usize;
        let rollout = self.ego_rollout(obs, steps, cruise);
        // Now: the ego where it is, with a margin ahead of its front bumper; then where its own
        // steering takes it.
        let ego_pos = obs.state.position_m;
        let heading = Vec2::from_heading(obs.state.yaw_rad);
        let now = OrientedBox::new(
            Pose2 {
                position: ego_pos + heading * (FORECAST_FRONT_MARGIN_M / 2.0),
                yaw_rad: obs.state.yaw_rad,
            },
            self.profile.extent.length_m + FORECAST_FRONT_MARGIN_M,
            self.profile.extent.width_m * FORECAST_WIDTH_FACTOR,
        );
        let ahead = self.pose_rollout(obs, &rollout).into_iter().map(|pose| {
            OrientedBox::new(
                pose,
                self.profile.extent.length_m,
                self.profile.extent.width_m * FORECAST_WIDTH_FACTOR,
            )
        });
        let moving: Vec<OrientedBox> = std::iter::once(now).chain(ahead).collect();
        if !overlaps_any(&moving, &others) {
            return false;
        }
        if !obs.route.points[obs.progress.index].in_junction {
            return true;
        }
        // Inside a junction: would stopping help? Stopped where its brakes leave it: straight
        // on from its own pose (not the route's, which a long vehicle in a turn is off).
        let v = obs.state.speed_mps().max(0.0);
        let stop_m = v * v / (2.0 * self.capability.max_decel_mps2);
        let stopped = OrientedBox::new(
            Pose2 {
                position: ego_pos + heading * stop_m,
                yaw_rad: obs.state.yaw_rad,
            },
            self.profile.extent.length_m,
            self.profile.extent.width_m * FORECAST_WIDTH_FACTOR,
        );
        // Driving on never drives into a road user that stands: that would not clear the
        // junction either.
        let standing: Vec<&NearbyActor> = others
            .iter()
            .copied()
            .filter(|o| o.speed_mps < STANDING_MPS)
            .collect();
        if overlaps_any(&moving, &standing) {
            return true;
        }
        !overlaps_any(&vec![stopped; moving.len()], &others)
    }
}

/// How far a vehicle travels in `t_s` at its current acceleration (as the TransFuser++ expert
/// rolls others out with their current controls), never backwards and never faster than
/// `FORECAST_MAX_SPEED_MPS` (or its current speed, if faster), m.
fn forecast_distance_m(other: &NearbyActor, t_s: f64) -> f64 {
    let (v, a) = (other.speed_mps.max(0.0), other.accel_mps2);
    let top = v.max(FORECAST_MAX_SPEED_MPS);
    if a > 0.0 {
        let t_top = (top - v) / a;
        if t_s <= t_top {
            v * t_s + 0.5 * a * t_s * t_s
        } else {
            v * t_top + 0.5 * a * t_top * t_top + top * (t_s - t_top)
        }
    } else if a < 0.0 {
        let t_stop = v / -a;
        let t = t_s.min(t_stop);
        v * t + 0.5 * a * t * t
    } else {
        v * t_s
    }
}

/// Whether the ego, in `ego_boxes[k]` at step k of the forecast, overlaps any of `others`
/// rolled out along their headings.
fn overlaps_any(ego_boxes: &[OrientedBox], others: &[&NearbyActor]) -> bool {
    ego_boxes.iter().enumerate().any(|(k, ego_box)| {
        let t = k as f64 * FORECAST_STEP_S;
        others.iter().any(|other| {
            let moved = other.pose.position
                + Vec2::from_heading(other.pose.yaw_rad) * forecast_distance_m(other, t);
            let margin = match other.kind {
                ActorKind::Vehicle => 0.0,
                ActorKind::Pedestrian => 2.0 * FORECAST_PEDESTRIAN_MARGIN_M,
            };
            ego_box.intersects(&OrientedBox::new(
                Pose2 {
                    position: moved,
                    yaw_rad: other.pose.yaw_rad,
                },
                other.length_m + margin,
                other.width_m + margin,
            ))
        })
    })
}

/// The speed at which each route point's curvature gives the lateral-acceleration limit.
fn curve_speeds(route: &EgoRoute, lateral_accel_mps2: f64) -> Vec<f64> {
    let n = route.points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 2).min(n - 1));
            let ds = route.points[b].s_m - route.points[a].s_m;
            if ds <= 0.0 {
                return f64::INFINITY;
            }
            let curvature =
                wrap_angle(route.points[b].yaw_rad - route.points[a].yaw_rad).abs() / ds;
            if curvature < 1e-4 {
                f64::INFINITY
            } else {
                (lateral_accel_mps2 / curvature).sqrt()
            }
        })
        .collect()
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
            if self.forecast_collision(obs, near_junction, cruise) {
                vehicle_hazard = true;
                target_speed = 0.0;
            }
        }
        let walker_hazard = self.rules.avoid_vehicles && self.pedestrian_in_path(obs);
        if walker_hazard {
            target_speed = 0.0;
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
            policy: None,
        };
        Ok((control, plan))
    }
}

/// The route's lane changes, as the lane each leaves and the lane it goes into (its first and
/// last points' lanes).
fn lane_changes(route: &EgoRoute) -> Vec<(&str, &str)> {
    let is_change = |p: &RoutePoint| {
        matches!(
            p.option,
            RoadOption::ChangeLaneLeft | RoadOption::ChangeLaneRight
        )
    };
    let points = &route.points;
    let mut changes = Vec::new();
    let mut entry: Option<&str> = None;
    for (i, p) in points.iter().enumerate() {
        if !is_change(p) {
            continue;
        }
        let first = *entry.get_or_insert(p.lane_id.as_str());
        if points.get(i + 1).is_none_or(|n| !is_change(n)) {
            changes.push((first, p.lane_id.as_str()));
            entry = None;
        }
    }
    changes
}

/// The lanes a lane change must find clear: those it moves into and across, and those that
/// lead into them.
#[derive(Debug, Clone, Default, PartialEq)]
struct LaneChangeWatch {
    /// The lanes of the edge it moves over after leaving its own: the target lane, and those
    /// between (a change two lanes over crosses one).
    crossed: BTreeSet<String>,
    /// The lanes and junction lanes that lead into a crossed lane, within the watched
    /// distance of its start (never the route's own lanes).
    upstream: BTreeSet<String>,
}

/// What each of the route's lane changes watches, by its target lane: the lanes it crosses,
/// and the lanes (and junction lanes) that lead into them within `within_m` of their start.
fn watch_of_lane_changes(
    route: &EgoRoute,
    map: &RoadMap,
    within_m: f64,
) -> BTreeMap<String, LaneChangeWatch> {
    // Lane -> the lanes that lead into it (a connection's junction lane in between).
    let mut into: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for lane in &map.lanes {
        for link in &lane.links {
            if link.via_lane.is_empty() {
                into.entry(link.to_lane.as_str())
                    .or_default()
                    .push(&lane.id);
            } else {
                into.entry(link.to_lane.as_str())
                    .or_default()
                    .push(&link.via_lane);
                into.entry(link.via_lane.as_str())
                    .or_default()
                    .push(&lane.id);
            }
        }
    }
    let points = &route.points;
    // The route's own lanes are not watched: who follows the ego there is behind it already.
    let own: BTreeSet<&str> = points.iter().map(|p| p.lane_id.as_str()).collect();
    let mut watches: BTreeMap<String, LaneChangeWatch> = BTreeMap::new();
    for (entry, target) in lane_changes(route) {
        let watch = watches.entry(target.to_owned()).or_default();
        watch.crossed.insert(target.to_owned());
        if let (Some(from), Some(to)) = (map.lane(entry), map.lane(target)) {
            let (low, high) = (from.index.min(to.index), from.index.max(to.index));
            for lane in map.edge_lanes(&to.edge_id) {
                if low < lane.index && lane.index < high {
                    watch.crossed.insert(lane.id.clone());
                }
            }
        }
        // Walk upstream, each lane entered at the distance of its end from the crossed lane's
        // start.
        let mut queue: std::collections::VecDeque<(&str, f64)> = watch
            .crossed
            .iter()
            .map(|lane| (lane.as_str(), 0.0))
            .collect();
        let mut found = BTreeSet::new();
        while let Some((lane, end_m)) = queue.pop_front() {
            for &from in into.get(lane).map_or(&[][..], Vec::as_slice) {
                let length_m = map.lane(from).map_or(0.0, |l| l.length_m);
                // No one comes out of a parking lane: its cars stand.
                let parking = map
                    .lane(from)
                    .is_some_and(|l| l.kind() == LaneKind::Parking);
                if own.contains(from)
                    || parking
                    || end_m >= within_m
                    || watch.crossed.contains(from)
                {
                    continue;
                }
                if found.insert(from.to_owned()) {
                    queue.push_back((from, end_m + length_m));
                }
            }
        }
        watch.upstream.extend(found);
    }
    watches
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road_map::{Lane, LaneLink, RoadParts, Turn};

    fn lane(id: &str, length_m: f64, to: &[(&str, &str)]) -> Lane {
        Lane {
            id: id.into(),
            edge_id: id.rsplit_once('_').map_or(id, |(edge, _)| edge).into(),
            index: id
                .rsplit_once('_')
                .map_or(0, |(_, i)| i.parse().unwrap_or(0)),
            internal: id.starts_with(':'),
            shape: vec![Vec2::new(0.0, 0.0), Vec2::new(length_m, 0.0)],
            width_m: 3.5,
            length_m,
            speed_limit_mps: 30.0,
            allowed: vec![],
            disallowed: vec![],
            links: to
                .iter()
                .map(|(to_lane, via_lane)| LaneLink {
                    to_lane: to_lane.to_string(),
                    via_lane: via_lane.to_string(),
                    turn: Turn::Straight,
                    signal: None,
                    longest_red_s: 0.0,
                })
                .collect(),
        }
    }

    fn point(lane_id: &str, s_m: f64, option: RoadOption) -> RoutePoint {
        RoutePoint {
            position: Vec2::new(s_m, 0.0),
            yaw_rad: 0.0,
            s_m,
            lane_id: lane_id.into(),
            lane_width_m: 3.5,
            speed_limit_mps: 30.0,
            option,
            in_junction: false,
        }
    }

    /// The map of `lanes`, and a route from a ramp (`ramp_0`) onto a highway's edge `m` that
    /// changes from `m_0` into `target`.
    fn ramp_merge(mut lanes: Vec<Lane>, target: &str) -> (RoadMap, EgoRoute) {
        lanes.sort_by(|a, b| a.id.cmp(&b.id));
        let map = RoadMap::build(RoadParts {
            lanes,
            ..RoadParts::default()
        });
        let route = EgoRoute {
            edges: vec!["ramp".into(), "m".into()],
            points: vec![
                point("ramp_0", 0.0, RoadOption::LaneFollow),
                point(":j_1_0", 80.0, RoadOption::LaneFollow),
                point("m_0", 90.0, RoadOption::ChangeLaneLeft),
                point(target, 150.0, RoadOption::ChangeLaneLeft),
                point(target, 190.0, RoadOption::LaneFollow),
            ],
            signals: vec![],
            left_turns: 0,
            right_turns: 0,
        };
        (map, route)
    }

    /// A ramp (`ramp_0`) joins a highway's edge `m` (its lanes `m_0`, `m_1`); the route changes
    /// from `m_0` into `m_1`. Upstream of `m_1`: its junction lane and the highway's edges
    /// before it, up to the watched distance; never the route's own lanes.
    #[test]
    fn the_lanes_leading_into_a_lane_changes_target_are_watched_upstream() {
        let lanes = vec![
            lane("far_0", 200.0, &[("h_0", ":j1_0_0")]),
            lane("h_0", 120.0, &[("m_1", ":j_0_0")]),
            lane(":j_0_0", 10.0, &[]),
            lane(":j1_0_0", 5.0, &[]),
            lane("ramp_0", 80.0, &[("m_0", ":j_1_0")]),
            lane(":j_1_0", 10.0, &[]),
            lane("m_0", 100.0, &[]),
            lane("m_1", 100.0, &[]),
        ];
        let (map, route) = ramp_merge(lanes, "m_1");
        let watched = watch_of_lane_changes(&route, &map, 150.0);
        let m1: Vec<&str> = watched["m_1"].upstream.iter().map(String::as_str).collect();
        // `far_0` ends 130 m before m_1 (10 + 120), within 150 m; its own junction lane too.
        assert_eq!(m1, [":j1_0_0", ":j_0_0", "far_0", "h_0"]);
        assert_eq!(watched.len(), 1);
        assert_eq!(watched["m_1"].crossed, BTreeSet::from(["m_1".to_owned()]));
        // A shorter watch stops at the first edge.
        let near = watch_of_lane_changes(&route, &map, 100.0);
        let m1: Vec<&str> = near["m_1"].upstream.iter().map(String::as_str).collect();
        assert_eq!(m1, [":j_0_0", "h_0"]);
    }

    /// A change two lanes over (`m_0` to `m_2`, on a ramp's merge) crosses `m_1`: a car there
    /// or coming into it from the highway's `h_1` is in its way as much as one in `m_2` (a
    /// slow van merging across the middle lane was hit there).
    #[test]
    fn a_change_across_two_lanes_watches_the_lane_between() {
        let lanes = vec![
            lane("h_1", 120.0, &[("m_1", ":j_0_1")]),
            lane("h_2", 120.0, &[("m_2", ":j_0_2")]),
            lane(":j_0_1", 10.0, &[]),
            lane(":j_0_2", 10.0, &[]),
            lane("ramp_0", 80.0, &[("m_0", ":j_1_0")]),
            lane(":j_1_0", 10.0, &[]),
            lane("m_0", 100.0, &[]),
            lane("m_1", 100.0, &[]),
            lane("m_2", 100.0, &[]),
        ];
        let (map, route) = ramp_merge(lanes, "m_2");
        assert_eq!(lane_changes(&route), [("m_0", "m_2")]);
        let watched = watch_of_lane_changes(&route, &map, 150.0);
        let crossed: Vec<&str> = watched["m_2"].crossed.iter().map(String::as_str).collect();
        assert_eq!(crossed, ["m_1", "m_2"]);
        let upstream: Vec<&str> = watched["m_2"].upstream.iter().map(String::as_str).collect();
        assert_eq!(upstream, [":j_0_1", ":j_0_2", "h_1", "h_2"]);
    }
}
