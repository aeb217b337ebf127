//! The expert's speed planning: the road's limit, the curvature ahead at a share of the
//! vehicle's lateral limit, the junction cap and red and yellow lights, each met by braking at
//! the vehicle's own normal deceleration; and IDM toward the leader, with the vehicle's
//! acceleration at its speed.

use super::{Expert, PLAN_POINTS, YELLOW_STOP_SHARE};
use crate::driver::{Observation, PlanPoint};
use crate::geometry::wrap_angle;
use crate::route::EgoRoute;
use crate::route_tracker::project;
use crate::scene::{LightState, NearbyActor};

/// Margin between the front bumper and the stop line when stopping, m.
const STOP_MARGIN_M: f64 = 1.0;
/// Slower than this the ego stands (a commitment to pass a yellow light lapses), m/s.
const STOPPED_MPS: f64 = 0.1;
/// IDM: minimum gap (PDM-Lite's 4 m) and time headway.
const IDM_MIN_GAP_M: f64 = 4.0;
const IDM_HEADWAY_S: f64 = 1.0;
/// IDM's acceleration becomes the target speed this far ahead in time, s.
pub(super) const IDM_TARGET_S: f64 = 0.3;
/// The target speed is the planned speed where the vehicle will be this much later (the
/// controller's lead), s.
const CONTROL_PREVIEW_S: f64 = 0.5;

/// What the speed plan stops for.
pub(super) struct Hazards {
    /// A red light, or a yellow one it can stop for.
    pub(super) light: bool,
    /// The lane of the route's next lane change has no gap for the ego.
    pub(super) lane_change: bool,
}

/// The speed from which a vehicle braking at `decel_mps2` reaches `v_end` in `d_m`.
fn braking_curve(v_end: f64, d_m: f64, decel_mps2: f64) -> f64 {
    (v_end * v_end + 2.0 * decel_mps2 * d_m.max(0.0)).sqrt()
}

/// The curvature at each route point, 1/m (from the heading change over two points either
/// side).
pub(super) fn curvatures_per_m(route: &EgoRoute) -> Vec<f64> {
    let n = route.points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(2), (i + 2).min(n - 1));
            let ds = route.points[b].s_m - route.points[a].s_m;
            if ds <= 0.0 {
                return 0.0;
            }
            wrap_angle(route.points[b].yaw_rad - route.points[a].yaw_rad).abs() / ds
        })
        .collect()
}

/// The speed at which each route point's curvature gives the lateral-acceleration limit.
pub(super) fn curve_speeds(curvatures_per_m: &[f64], lateral_accel_mps2: f64) -> Vec<f64> {
    curvatures_per_m
        .iter()
        .map(|&curvature| {
            if curvature < 1e-4 {
                f64::INFINITY
            } else {
                (lateral_accel_mps2 / curvature).sqrt()
            }
        })
        .collect()
}

impl Expert {
    /// The speed plan: the planned speed at each plan point, the target speed now (the planned
    /// speed where the vehicle will be after the controller's preview) and the hazards it
    /// stops for.
    pub(super) fn speed_plan(&mut self, obs: &Observation<'_>) -> (Vec<PlanPoint>, f64, Hazards) {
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
                // A commitment to pass on yellow lapses once the ego stands before the line
                // (something else stopped it there): it then waits for the next green.
                if v < STOPPED_MPS {
                    self.committed
                        .retain(|s| (s - signal.stop_s_m).abs() >= 0.5);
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
                        // Within the margin it can still stop if its stopping distance ends
                        // before the line itself (a vehicle standing at the line always can).
                        let can_stop = if d > 0.0 {
                            needed <= limit * max_decel
                        } else {
                            v * v / (2.0 * limit * max_decel) <= d + STOP_MARGIN_M
                        };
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
                .map(|&(sj, vj)| braking_curve(vj, sj - s, self.stop_decel_mps2))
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

    /// IDM toward the leader on the path ahead: the acceleration it allows, and the leader.
    pub(super) fn follow_leader(
        &self,
        obs: &Observation<'_>,
        cruise: f64,
    ) -> Option<(f64, String)> {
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
}
