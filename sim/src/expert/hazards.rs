//! The expert's hazards: nearby vehicles and pedestrians (with a berth around them)
//! forecast a few seconds ahead (as the TransFuser++ expert) against the ego rolled out with
//! its own acceleration and steering, so a slow vehicle waits for longer gaps and the forecast
//! sweeps where its body goes; and pedestrians standing or walking in its path.

use super::{Expert, STANDING_MPS};
use crate::Pose2;
use crate::boxes::OrientedBox;
use crate::driver::Observation;
use crate::geometry::Vec2;
use crate::lane_paths::straight_on;
use crate::route_tracker::{RouteProgress, project};
use crate::scene::{ActorKind, NearbyActor};

/// Forecast horizons (TransFuser++: 4 s in junctions, 1 s elsewhere) and their sampling.
const FORECAST_JUNCTION_S: f64 = 4.0;
const FORECAST_ROAD_S: f64 = 1.5;
/// The forecast reaches at least this beyond the time the vehicle needs to stop, s.
const FORECAST_STOP_MARGIN_S: f64 = 0.5;
pub(super) const FORECAST_STEP_S: f64 = 0.25;
/// Vehicles this near are forecast (TransFuser++: 30 m); near junctions, as far as a vehicle at
/// the junction speed limit covers in the horizon (cross traffic at 14 m/s for 4 s).
const FORECAST_RADIUS_M: f64 = 30.0;
const FORECAST_JUNCTION_RADIUS_M: f64 = 60.0;
/// The forecast's ego box is this much wider than the body.
const FORECAST_WIDTH_FACTOR: f64 = 1.1;
/// A pedestrian is forecast with this berth on every side, m: a person may turn or step
/// aside at any moment, and a driver passes them wide.
const FORECAST_PEDESTRIAN_MARGIN_M: f64 = 0.75;
/// A person standing still (slower than this, m/s) is passed with a smaller berth, at a crawl:
/// as a driver edges past someone waiting on the centre line, instead of waiting for them to
/// go (who may be waiting for the car: SUMO's kuehne, the scenario's pedestrian).
const STANDING_PERSON_MPS: f64 = 0.2;
const PASSING_BERTH_M: f64 = 0.4;
pub(super) const PASSING_SPEED_MPS: f64 = 2.0;
/// A pedestrian in the ego's path is a hazard this far beyond its stopping distance, m.
const PATH_PEDESTRIAN_AHEAD_M: f64 = 6.0;
/// A pedestrian walking away from the ego's path is let go once this far beyond its side, m.
const CLEAR_OF_BODY_M: f64 = 0.5;
/// ... and walking away from its path at least this fast, m/s (people walk at 1-1.5 m/s).
const WALKING_AWAY_MPS: f64 = 0.4;
/// Margin ahead of the ego's front bumper in the forecast's first (current) box, m.
const FORECAST_FRONT_MARGIN_M: f64 = 1.0;
/// Other vehicles are forecast accelerating up to this speed (a 50 km/h street's; one already
/// faster keeps its speed), m/s.
const FORECAST_MAX_SPEED_MPS: f64 = 14.0;
/// The ego is forecast moving at least this fast, m/s.
const FORECAST_MIN_SPEED_MPS: f64 = 2.0;

impl Expert {
    /// Whether a pedestrian is in the ego's path within its stopping distance and
    /// [`PATH_PEDESTRIAN_AHEAD_M`] more: on the route ahead of its front (or beside it), and
    /// nearer the route's centre-line than the ego's half width, the pedestrian's and the
    /// forecast's berth. A pedestrian who turns back in the road is not forecast where they
    /// go; while they are on the ego's path, it waits.
    pub(super) fn pedestrian_in_path(&self, obs: &Observation<'_>) -> Option<String> {
        let v = obs.state.speed_mps().max(0.0);
        let reach_m = v * v / (2.0 * self.stop_decel_mps2)
            + PATH_PEDESTRIAN_AHEAD_M
            + v * crate::STEP_LENGTH_S * 2.0;
        self.pedestrians_along_path(obs, reach_m)
            .find(|(o, at)| {
                at.lateral_m.abs() < self.path_band_m(o, berth_m(o))
                    && !self.walks_out_of_path(obs, o, at.index)
            })
            .map(|(o, _)| o.id.clone())
    }

    /// Whether the ego is about to pass a person standing within the full berth of its path
    /// (beyond the smaller one it passes them with): then it goes by at
    /// [`PASSING_SPEED_MPS`] at most.
    pub(super) fn passes_a_standing_person(&self, obs: &Observation<'_>) -> bool {
        let v = obs.state.speed_mps().max(0.0);
        let reach_m = (v * v - PASSING_SPEED_MPS * PASSING_SPEED_MPS).max(0.0)
            / (2.0 * self.stop_decel_mps2)
            + PATH_PEDESTRIAN_AHEAD_M;
        self.pedestrians_along_path(obs, reach_m).any(|(o, at)| {
            o.speed_mps < STANDING_PERSON_MPS
                && at.lateral_m.abs() < self.path_band_m(o, FORECAST_PEDESTRIAN_MARGIN_M)
        })
    }

    /// The pedestrians beside the route from the ego's rear to `reach_m` ahead of its front,
    /// each with where it projects onto the route.
    fn pedestrians_along_path<'a>(
        &'a self,
        obs: &'a Observation<'a>,
        reach_m: f64,
    ) -> impl Iterator<Item = (&'a NearbyActor, RouteProgress)> + 'a {
        let front_s = obs.progress.s_m + self.profile.extent.length_m / 2.0;
        obs.nearby
            .iter()
            .filter(|o| o.kind == ActorKind::Pedestrian)
            .filter(move |o| o.pose.position.distance(obs.state.position_m) <= reach_m + 10.0)
            .map(|o| {
                let at = project(obs.route, o.pose.position, obs.progress.index, 0.0, 80.0);
                (o, at)
            })
            .filter(move |(_, at)| {
                at.s_m > front_s - self.profile.extent.length_m && at.s_m < front_s + reach_m
            })
    }

    /// How near the route's centre-line a pedestrian is in the ego's path: its half width,
    /// the berth and the pedestrian's half size, m.
    fn path_band_m(&self, o: &NearbyActor, berth_m: f64) -> f64 {
        self.profile.extent.width_m / 2.0 + berth_m + o.width_m.max(o.length_m) / 2.0
    }

    /// Whether pedestrian `o` (nearest route point `index`) is already clear of the ego's
    /// body and walking away from its path, as a driver lets someone go who has crossed in
    /// front: farther from the centre-line than the ego's half width and
    /// [`CLEAR_OF_BODY_M`], and moving away from it at [`WALKING_AWAY_MPS`] or more. The
    /// forecast still sweeps them where they walk, with its berth. (SUMO's Ingolstadt: at a
    /// busy crossing an ego at the line waited out whole greens for people who had crossed
    /// its path and were stepping off the far side while the next ones came.)
    fn walks_out_of_path(&self, obs: &Observation<'_>, o: &NearbyActor, index: usize) -> bool {
        let point = &obs.route.points[index.min(obs.route.points.len() - 1)];
        let left = Vec2::from_heading(point.yaw_rad + std::f64::consts::FRAC_PI_2);
        let offset = (o.pose.position - point.position).dot(left);
        let lateral_mps = Vec2::from_heading(o.pose.yaw_rad).dot(left) * o.speed_mps;
        offset.abs() > self.profile.extent.width_m / 2.0 + CLEAR_OF_BODY_M
            && offset * lateral_mps > 0.0
            && lateral_mps.abs() >= WALKING_AWAY_MPS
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

    /// Forecasts the ego along its own steering and other vehicles at their current
    /// acceleration; the id of the road user it would meet when a collision is predicted
    /// within the horizon. Near a junction a predicted collision that the ego can neither avoid
    /// nor put off by stopping (stopped where its brakes leave it, it would be hit as soon, as
    /// when a turn has already taken it into crossing traffic's lane) is no reason to stop: it
    /// drives on and clears the junction, unless its way on runs into a road user that stands.
    pub(super) fn forecast_collision(
        &self,
        obs: &Observation<'_>,
        in_junction: bool,
        cruise: f64,
    ) -> Option<String> {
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
            return None;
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
        let forecasts = self.forecasts(&others, moving.len());
        let (met_step, met) = overlaps_any(&moving, &forecasts)?;
        if !obs.route.points[obs.progress.index].in_junction {
            return Some(met.id.clone());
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
        let (standing, moving_others): (Vec<Forecast>, Vec<Forecast>) = forecasts
            .into_iter()
            .partition(|f| f.actor.speed_mps < STANDING_MPS);
        if let Some((_, standing)) = overlaps_any(&moving, &standing) {
            return Some(standing.id.clone());
        }
        // Stopping helps when it avoids the collision or puts it off: standing, the ego is where
        // the background vehicles whose way meets it stop short of (traffic's yielding).
        let stopped = vec![stopped; moving.len()];
        [
            overlaps_any(&stopped, &standing),
            overlaps_any(&stopped, &moving_others),
        ]
        .into_iter()
        .flatten()
        .map(|(k, _)| k)
        .min()
        .is_none_or(|k| k > met_step)
        .then(|| met.id.clone())
    }
}

/// The berth the ego keeps round a pedestrian: the smaller passing one round a person standing
/// still, m.
fn berth_m(o: &NearbyActor) -> f64 {
    if o.speed_mps < STANDING_PERSON_MPS {
        PASSING_BERTH_M
    } else {
        FORECAST_PEDESTRIAN_MARGIN_M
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

/// Where a road user is forecast at each step: vehicles along their lanes when the expert
/// knows them (`LanePaths`), everyone else straight on along their heading.
struct Forecast<'a> {
    actor: &'a NearbyActor,
    /// Its box's centre pose at each step of the forecast.
    poses: Vec<Pose2>,
}

impl Expert {
    /// Every one of `others` forecast over `steps` steps.
    fn forecasts<'a>(&self, others: &[&'a NearbyActor], steps: usize) -> Vec<Forecast<'a>> {
        others
            .iter()
            .map(|&actor| {
                let distances: Vec<f64> = (0..steps)
                    .map(|k| forecast_distance_m(actor, k as f64 * FORECAST_STEP_S))
                    .collect();
                let poses = if actor.kind == ActorKind::Vehicle {
                    self.lane_paths.roll_vehicle(actor, &distances)
                } else {
                    straight_on(actor.pose, &distances)
                };
                Forecast { actor, poses }
            })
            .collect()
    }
}

/// The first of `others` that the ego, in `ego_boxes[k]` at step k of the forecast, overlaps,
/// with that step.
fn overlaps_any<'a>(
    ego_boxes: &[OrientedBox],
    others: &[Forecast<'a>],
) -> Option<(usize, &'a NearbyActor)> {
    ego_boxes.iter().enumerate().find_map(|(k, ego_box)| {
        others
            .iter()
            .find(|other| {
                let o = other.actor;
                let margin = match o.kind {
                    ActorKind::Vehicle => 0.0,
                    ActorKind::Pedestrian => 2.0 * berth_m(o),
                };
                other.poses.get(k).is_some_and(|&pose| {
                    ego_box.intersects(&OrientedBox::new(
                        pose,
                        o.length_m + margin,
                        o.width_m + margin,
                    ))
                })
            })
            .map(|other| (k, other.actor))
    })
}
