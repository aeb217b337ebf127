//! The rule-based expert autopilot. It follows the ego route with pure pursuit from the rear
//! axle (so the wheelbase sets the geometry), plans speeds from the speed limit, the curvature
//! ahead with a vehicle-specific lateral-acceleration limit, a junction cap and red lights,
//! keeps its gap to the leader with IDM using the vehicle's own braking, and forecasts nearby
//! vehicles a few seconds ahead (as the TransFuser++ expert does) to yield instead of colliding.
//! Accelerations become throttle and brake through the vehicle's own force limits.

use serde::{Deserialize, Serialize};

use mvdata_schemas::VehicleProfile;
use mvdata_schemas::performance::GRAVITY_MPS2;
use mvdata_traffic::Pose2;
use mvdata_traffic::geometry::{Vec2, wrap_angle};
use mvdata_traffic::route::{EgoRoute, RoadOption};
use mvdata_traffic::scene::{LightState, NearbyVehicle, RouteSignalState};

use crate::boxes::OrientedBox;
use crate::dynamics::{Control, VehicleParams, VehicleState};
use crate::route_tracker::{RouteProgress, project};

/// Points of the plan (the path ahead at the route spacing, with planned speeds).
pub const PLAN_POINTS: usize = 20;
/// Speed through junctions, m/s (TransFuser++'s expert uses 5).
const JUNCTION_SPEED_MPS: f64 = 6.0;
/// Assumed yellow phase when deciding whether a vehicle can stop for yellow lights, s.
const ASSUMED_YELLOW_S: f64 = 3.0;
/// Margin between the front bumper and the stop line when stopping, m.
const STOP_MARGIN_M: f64 = 1.0;
/// IDM: minimum gap (PDM-Lite's 4 m) and time headway.
const IDM_MIN_GAP_M: f64 = 4.0;
const IDM_HEADWAY_S: f64 = 1.0;
/// Forecast horizons (TransFuser++: 4 s in junctions, 1 s elsewhere) and their sampling.
const FORECAST_JUNCTION_S: f64 = 4.0;
const FORECAST_ROAD_S: f64 = 1.5;
const FORECAST_STEP_S: f64 = 0.25;
const FORECAST_RADIUS_M: f64 = 30.0;
/// Gain from speed error to desired acceleration, 1/s.
const SPEED_GAIN_PER_S: f64 = 1.0;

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

/// What the expert sees each step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    pub state: &'a VehicleState,
    pub route: &'a EgoRoute,
    pub progress: RouteProgress,
    pub nearby: &'a [NearbyVehicle],
    pub signals: &'a [RouteSignalState],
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
    /// Id of the leader the gap is kept to, if any.
    pub leader: Option<String>,
}

/// Anything that drives the ego: the expert, or a scripted driver in a test.
pub trait Driver {
    fn drive(&mut self, obs: &Observation<'_>) -> (Control, Plan);
}

/// The expert for one vehicle.
#[derive(Debug, Clone)]
pub struct Expert {
    profile: VehicleProfile,
    params: VehicleParams,
    rules: ExpertRules,
    /// Curvature-limited speed per route point.
    curve_speed_mps: Vec<f64>,
    lateral_accel_mps2: f64,
    plan_decel_mps2: f64,
    cruise_cap_mps: f64,
    /// Signals (by stop arc length) the expert committed to pass on yellow.
    committed: Vec<f64>,
    speed_integral: f64,
}

impl Expert {
    pub fn new(profile: &VehicleProfile, route: &EgoRoute, rules: ExpertRules) -> Expert {
        let params = VehicleParams::from_profile(profile);
        // Static stability: a taller, narrower vehicle tips at lower lateral acceleration.
        // The CARLA centre-of-mass offsets are PhysX tuning, so the height of the centre of mass
        // is taken as 40 % of the body height.
        let cg_height_m = 0.4 * profile.extent.height_m;
        let static_stability = profile.track_width_m / (2.0 * cg_height_m);
        let lateral_accel_mps2 =
            (0.4 * params.mu * GRAVITY_MPS2).min(0.3 * static_stability * GRAVITY_MPS2);
        let max_decel = params.max_brake_decel_mps2();
        let plan_decel_mps2 = (0.5 * max_decel).clamp(0.5, 3.0);
        // Slow enough that a light turning yellow can always be either stopped for or cleared.
        let cruise_cap_mps = 2.0 * 0.8 * max_decel * ASSUMED_YELLOW_S;
        let curve_speed_mps = curve_speeds(route, lateral_accel_mps2);
        Expert {
            profile: profile.clone(),
            params,
            rules,
            curve_speed_mps,
            lateral_accel_mps2,
            plan_decel_mps2,
            cruise_cap_mps,
            committed: Vec::new(),
            speed_integral: 0.0,
        }
    }

    /// The lateral-acceleration limit the expert plans turns with, m/s².
    pub fn lateral_accel_limit_mps2(&self) -> f64 {
        self.lateral_accel_mps2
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
        let heading = Vec2::from_heading(s.yaw_rad);
        let wheelbase = self.params.wheelbase_m;
        let rear = Vec2::new(s.position_m[0], s.position_m[1]) - heading * (wheelbase / 2.0);
        let lookahead = (wheelbase + 1.5).max(4.0) + 0.5 * s.speed_mps();
        let rear_progress = project(obs.route, rear, obs.progress.index, 10.0, 10.0);
        let aim_s = rear_progress.s_m + lookahead;
        let points = &obs.route.points;
        let aim_index = points
            .partition_point(|p| p.s_m < aim_s)
            .min(points.len() - 1);
        let aim = points[aim_index].position;
        let to_aim = aim - rear;
        let alpha = wrap_angle(to_aim.heading() - s.yaw_rad);
        let distance = to_aim.norm().max(1.0);
        let delta = (2.0 * wheelbase * alpha.sin() / distance).atan();
        let max_angle =
            self.params.max_road_wheel_angle_rad * self.profile.steer_factor_at(s.speed_mps());
        ((delta / max_angle).clamp(-1.0, 1.0), aim)
    }

    /// Speed constraints ahead: the allowed speed per plan point and the acceleration each
    /// constraint requires now.
    fn speed_plan(&mut self, obs: &Observation<'_>) -> (Vec<PlanPoint>, f64, bool) {
        let route = obs.route;
        let v = obs.state.speed_mps().max(0.0);
        let here = obs.progress.index;
        let s_here = obs.progress.s_m;
        let mut required = SPEED_GAIN_PER_S * (self.cruise_at(route, here) - v);
        let horizon_m = v * v / (2.0 * self.plan_decel_mps2) + 30.0;
        let mut allowed_ahead = Vec::new();
        let mut i = here;
        while i < route.points.len() && route.points[i].s_m <= s_here + horizon_m {
            let d = (route.points[i].s_m - s_here).max(0.0);
            let vi = self.cruise_at(route, i);
            if vi < v && d > 0.5 {
                required = required.min((vi * vi - v * v) / (2.0 * d));
            }
            allowed_ahead.push((i, vi));
            i += 1;
        }
        // Red and yellow lights: stop with the front bumper before the line.
        let mut light_hazard = false;
        let half_length = self.profile.extent.length_m / 2.0;
        let max_decel = self.params.max_brake_decel_mps2();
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
                        let can_stop = d > 0.0 && v * v / (2.0 * d) <= 0.8 * max_decel;
                        if !can_stop && !committed {
                            self.committed.push(signal.stop_s_m);
                        }
                        can_stop && !committed
                    }
                    LightState::Green | LightState::Off => false,
                };
                if must_stop {
                    light_hazard = true;
                    stop_s = stop_s.min(s_here + d.max(0.0));
                    required = required.min(if d > 0.3 {
                        -(v * v) / (2.0 * d)
                    } else {
                        -max_decel
                    });
                    break;
                }
            }
        }
        let path = (0..PLAN_POINTS)
            .map(|k| {
                let index = (here + k).min(route.points.len() - 1);
                let p = &route.points[index];
                let mut speed = allowed_ahead
                    .iter()
                    .filter(|(j, _)| *j >= index)
                    .map(|(j, vj)| {
                        let d = (route.points[*j].s_m - p.s_m).max(0.0);
                        (vj * vj + 2.0 * self.plan_decel_mps2 * d).sqrt()
                    })
                    .fold(self.cruise_at(route, index), f64::min);
                if p.s_m >= stop_s {
                    speed = 0.0;
                } else if stop_s.is_finite() {
                    speed = speed.min((2.0 * self.plan_decel_mps2 * (stop_s - p.s_m)).sqrt());
                }
                PlanPoint {
                    position: p.position,
                    speed_mps: speed,
                }
            })
            .collect();
        (path, required, light_hazard)
    }

    /// IDM toward the leader on the path ahead: the acceleration it allows, and the leader.
    fn follow_leader(&self, obs: &Observation<'_>, cruise: f64) -> Option<(f64, String)> {
        let v = obs.state.speed_mps();
        let route = obs.route;
        let half_length = self.profile.extent.length_m / 2.0;
        let mut best: Option<(f64, &NearbyVehicle)> = None;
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
        let a_max = (self.profile.max_drive_force_n(v.max(1.0)) / self.params.mass_kg)
            .min(self.params.mu * GRAVITY_MPS2)
            .max(0.5);
        let b = self.plan_decel_mps2;
        let dv = v - leader.speed_mps;
        let desired_gap =
            IDM_MIN_GAP_M + (v * IDM_HEADWAY_S + v * dv / (2.0 * (a_max * b).sqrt())).max(0.0);
        let accel = if gap <= 0.5 {
            -self.params.max_brake_decel_mps2()
        } else {
            a_max * (1.0 - (v / cruise.max(0.1)).powi(4) - (desired_gap / gap).powi(2))
        };
        Some((accel, leader.id.clone()))
    }

    /// Forecasts the ego along its route and other vehicles at constant velocity; true when a
    /// collision is predicted within the horizon.
    fn forecast_collision(&self, obs: &Observation<'_>, in_junction: bool) -> bool {
        let route = obs.route;
        let ego_pos = Vec2::new(obs.state.position_m[0], obs.state.position_m[1]);
        let heading = Vec2::from_heading(obs.state.yaw_rad);
        let length = self.profile.extent.length_m;
        let width = self.profile.extent.width_m * 1.1;
        let horizon = if in_junction {
            FORECAST_JUNCTION_S
        } else {
            FORECAST_ROAD_S
        };
        let ego_speed = obs.state.speed_mps().max(2.0);
        let others: Vec<&NearbyVehicle> = obs
            .nearby
            .iter()
            .filter(|o| o.pose.position.distance(ego_pos) <= FORECAST_RADIUS_M)
            // Vehicles behind the ego follow it; they are theirs to avoid.
            .filter(|o| {
                let rel = o.pose.position - ego_pos;
                rel.x * heading.x + rel.y * heading.y > -length / 2.0
            })
            .collect();
        if others.is_empty() {
            return false;
        }
        let steps = (horizon / FORECAST_STEP_S) as usize;
        for k in 1..=steps {
            let t = k as f64 * FORECAST_STEP_S;
            let s = obs.progress.s_m + ego_speed * t;
            let points = &route.points;
            let i = points.partition_point(|p| p.s_m < s).min(points.len() - 1);
            let ego_box = OrientedBox::new(
                Pose2 {
                    position: points[i].position,
                    yaw_rad: points[i].yaw_rad,
                },
                length,
                width,
            );
            for other in &others {
                let moved = other.pose.position
                    + Vec2::from_heading(other.pose.yaw_rad) * (other.speed_mps * t);
                let other_box = OrientedBox::new(
                    Pose2 {
                        position: moved,
                        yaw_rad: other.pose.yaw_rad,
                    },
                    other.length_m,
                    other.width_m,
                );
                if ego_box.intersects(&other_box) {
                    return true;
                }
            }
        }
        false
    }

    /// Throttle and brake for a desired acceleration, from the vehicle's force limits, with an
    /// integral term for what the model leaves out (gear changes, drivetrain lag).
    fn pedals(&mut self, accel_mps2: f64, target_speed: f64, v: f64, dt_s: f64) -> (f64, f64) {
        let m = self.params.mass_kg;
        let resistance = self.profile.resistance_n(v.max(0.0)) * if v > 0.05 { 1.0 } else { 0.0 };
        if target_speed < 0.05 && v < 0.3 {
            self.speed_integral = 0.0;
            return (0.0, 1.0);
        }
        self.speed_integral = (self.speed_integral + (target_speed - v) * dt_s).clamp(-2.0, 2.0);
        let force = m * (accel_mps2 + 0.3 * self.speed_integral) + resistance;
        if force >= 0.0 {
            let available = self
                .profile
                .max_drive_force_n(v.max(0.5))
                .min(self.params.mu * m * GRAVITY_MPS2);
            ((force / available.max(1.0)).clamp(0.0, 1.0), 0.0)
        } else {
            (
                0.0,
                (-force / self.params.max_brake_force_n).clamp(0.0, 1.0),
            )
        }
    }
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
    fn drive(&mut self, obs: &Observation<'_>) -> (Control, Plan) {
        const DT_S: f64 = mvdata_traffic::sumo::STEP_LENGTH_S;
        let v = obs.state.speed_mps();
        let (steer, aim_point) = self.steer(obs);
        let point = &obs.route.points[obs.progress.index];
        let cruise = self.cruise_at(obs.route, obs.progress.index);
        let (path, mut accel, light_hazard) = self.speed_plan(obs);
        let mut leader = None;
        let mut vehicle_hazard = false;
        if self.rules.avoid_vehicles {
            if let Some((a, id)) = self.follow_leader(obs, cruise) {
                accel = accel.min(a);
                leader = Some(id);
            }
            // Near junctions, look further ahead.
            let near_junction = obs.route.points[obs.progress.index..]
                .iter()
                .take(12)
                .any(|p| p.in_junction);
            if self.forecast_collision(obs, near_junction) {
                vehicle_hazard = true;
                accel = accel.min(-self.params.max_brake_decel_mps2());
            }
        }
        let max_decel = self.params.max_brake_decel_mps2();
        accel = accel.clamp(-max_decel, 3.0);
        let target_speed = if vehicle_hazard || (light_hazard && accel < 0.0 && v < 0.5) {
            0.0
        } else {
            (v + accel).clamp(0.0, cruise)
        };
        let (throttle, brake) = self.pedals(accel, target_speed, v, DT_S);
        let control = Control {
            throttle,
            steer,
            brake,
        };
        let plan = Plan {
            path,
            target_speed_mps: target_speed,
            aim_point,
            command: point.option,
            in_junction: point.in_junction,
            vehicle_hazard,
            light_hazard,
            leader,
        };
        (control, plan)
    }
}
