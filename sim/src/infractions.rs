//! Infractions and driving scores with CARLA leaderboard semantics: collisions, red lights,
//! driving outside the lanes, route deviation, blocked and route timeout; route completion
//! RC, infraction penalty IP (a product of penalties, scaled by the share driven outside the
//! lanes) and driving score DS = RC x IP.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use mvdata_schemas::EpisodeStatus;

use crate::Pose2;
use crate::geometry::{Vec2, wrap_angle};
use crate::route::EgoRoute;
use crate::scene::{ActorKind, LightState, NearbyActor, RouteSignalState};

use crate::boxes::OrientedBox;
use crate::dynamics::VehicleState;
use crate::route_tracker::RouteProgress;

/// Leaderboard penalties.
pub const PENALTY_COLLISION_PEDESTRIAN: f64 = 0.50;
pub const PENALTY_COLLISION_VEHICLE: f64 = 0.60;
pub const PENALTY_COLLISION_STATIC: f64 = 0.65;
pub const PENALTY_RED_LIGHT: f64 = 0.70;
pub const PENALTY_STOP_SIGN: f64 = 0.80;
/// Off the route by more than this ends the episode, m.
pub const ROUTE_DEVIATION_M: f64 = 30.0;
/// Outside the lane: farther than half the lane width plus this from the lane centre, m.
pub const OUTSIDE_LANE_MARGIN_M: f64 = 1.3;
/// Slower than this counts as standing still (blocked), m/s.
pub const BLOCKED_SPEED_MPS: f64 = 0.1;
/// Repeated collisions with the same vehicle count once within this time, s (the leaderboard's
/// `MAX_ID_TIME`).
const COLLISION_COOLDOWN_S: f64 = 5.0;
/// A collision within this distance of an earlier one counts no more, m (the leaderboard's
/// `MIN_AREA_OF_COLLISION`): a stopped ego hit again and again, by one vehicle or by many, is
/// one collision.
const COLLISION_AREA_M: f64 = 3.0;
/// An earlier collision's place is forgotten once the ego is farther from it than this, m
/// (the leaderboard's `MAX_AREA_OF_COLLISION`).
const COLLISION_AREA_FORGOTTEN_M: f64 = 5.0;

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InfractionKind {
    CollisionVehicle,
    CollisionStatic,
    CollisionPedestrian,
    RedLight,
    StopSign,
    RouteDeviation,
    Blocked,
    RouteTimeout,
}

impl InfractionKind {
    /// The factor the infraction multiplies IP by (1 for those that end the episode instead).
    pub fn penalty(self) -> f64 {
        match self {
            InfractionKind::CollisionVehicle => PENALTY_COLLISION_VEHICLE,
            InfractionKind::CollisionStatic => PENALTY_COLLISION_STATIC,
            InfractionKind::CollisionPedestrian => PENALTY_COLLISION_PEDESTRIAN,
            InfractionKind::RedLight => PENALTY_RED_LIGHT,
            InfractionKind::StopSign => PENALTY_STOP_SIGN,
            InfractionKind::RouteDeviation
            | InfractionKind::Blocked
            | InfractionKind::RouteTimeout => 1.0,
        }
    }
}

/// One infraction event.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Infraction {
    pub kind: InfractionKind,
    pub time_s: f64,
    pub position: Vec2,
    /// The other party (vehicle id, or the traffic light and its signal index).
    pub other: Option<String>,
    /// A vehicle collision into the back of a vehicle ahead going the ego's way (its centre
    /// ahead of the ego's front half, heading within 45 degrees): what late braking causes.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub rear_end: bool,
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EpisodeEnd {
    Completed,
    RouteDeviation,
    Blocked,
    RouteTimeout,
}

/// The episode's scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scores {
    /// Percent of the route's length passed.
    pub route_completion: f64,
    /// Product of penalties (1 = none).
    pub infraction_penalty: f64,
    /// RC x IP, percent.
    pub driving_score: f64,
    /// Percent of the distance driven outside the lanes.
    pub outside_lane_pct: f64,
}

impl Scores {
    /// Clean: nothing lost (DS = 100).
    pub fn is_clean(&self) -> bool {
        self.driving_score >= 100.0 - 1e-9
    }

    /// The status of a recorded episode: clean or with an infraction.
    pub fn status(&self) -> EpisodeStatus {
        if self.is_clean() {
            EpisodeStatus::Clean
        } else {
            EpisodeStatus::Infraction
        }
    }
}

/// Limits of an episode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeLimits {
    /// Standing still for longer ends the episode (leaderboard: 180 s).
    pub blocked_after_s: f64,
    /// Route timeout per metre of route, plus a constant (leaderboard: 0.8 s/m + 5 s).
    pub timeout_s_per_m: f64,
    pub timeout_base_s: f64,
}

impl Default for EpisodeLimits {
    fn default() -> Self {
        EpisodeLimits {
            blocked_after_s: 180.0,
            timeout_s_per_m: 0.8,
            timeout_base_s: 5.0,
        }
    }
}

/// Watches the ego step by step.
#[derive(Debug, Clone)]
pub struct InfractionMonitor {
    limits: EpisodeLimits,
    route_length_m: f64,
    ego_length_m: f64,
    ego_width_m: f64,
    events: Vec<Infraction>,
    last_collision_s: BTreeMap<String, f64>,
    /// Where the ego was at each counted collision it has not driven away from.
    collision_places: Vec<Vec2>,
    standing_since_s: Option<f64>,
    previous_front_s: Option<f64>,
    previous_position: Option<Vec2>,
    distance_m: f64,
    outside_m: f64,
    progress_s: f64,
    goal_distance_m: f64,
    end: Option<EpisodeEnd>,
}

impl InfractionMonitor {
    pub fn new(
        route: &EgoRoute,
        ego_length_m: f64,
        ego_width_m: f64,
        limits: EpisodeLimits,
    ) -> Self {
        InfractionMonitor {
            limits,
            route_length_m: route.length_m(),
            ego_length_m,
            ego_width_m,
            events: Vec::new(),
            last_collision_s: BTreeMap::new(),
            collision_places: Vec::new(),
            standing_since_s: None,
            previous_front_s: None,
            previous_position: None,
            distance_m: 0.0,
            outside_m: 0.0,
            progress_s: 0.0,
            goal_distance_m: f64::INFINITY,
            end: None,
        }
    }

    /// All events so far.
    pub fn events(&self) -> &[Infraction] {
        &self.events
    }

    pub fn end(&self) -> Option<EpisodeEnd> {
        self.end
    }

    /// Checks the ego at time `time_s`; returns the events this step added. After an end is
    /// reached further updates add nothing.
    pub fn update(
        &mut self,
        time_s: f64,
        state: &VehicleState,
        progress: RouteProgress,
        route: &EgoRoute,
        nearby: &[NearbyActor],
        signals: &[RouteSignalState],
    ) -> &[Infraction] {
        let first_new = self.events.len();
        if self.end.is_some() {
            return &self.events[first_new..];
        }
        let position = state.position_m;
        let add = |events: &mut Vec<Infraction>, kind, other: Option<String>, rear_end| {
            events.push(Infraction {
                kind,
                time_s,
                position,
                other,
                rear_end,
            })
        };

        // Collisions: the ego's box against every nearby box, counted as the leaderboard counts
        // them (once per vehicle within the cooldown, once per place).
        self.collision_places
            .retain(|p| p.distance(position) <= COLLISION_AREA_FORGOTTEN_M);
        let ego_box = OrientedBox::new(
            Pose2 {
                position,
                yaw_rad: state.yaw_rad,
            },
            self.ego_length_m,
            self.ego_width_m,
        );
        for other in nearby {
            if other.pose.position.distance(position) > self.ego_length_m + other.length_m {
                continue;
            }
            let other_box = OrientedBox::new(other.pose, other.length_m, other.width_m);
            if !ego_box.intersects(&other_box) {
                continue;
            }
            let recent = self
                .last_collision_s
                .get(&other.id)
                .is_some_and(|t| time_s - t < COLLISION_COOLDOWN_S);
            self.last_collision_s.insert(other.id.clone(), time_s);
            let same_place = self
                .collision_places
                .iter()
                .any(|p| p.distance(position) <= COLLISION_AREA_M);
            if !recent && !same_place {
                self.collision_places.push(position);
                let kind = if other.kind == ActorKind::Pedestrian {
                    InfractionKind::CollisionPedestrian
                } else if other.id.starts_with("parked.") {
                    InfractionKind::CollisionStatic
                } else {
                    InfractionKind::CollisionVehicle
                };
                let ahead = Pose2 {
                    position,
                    yaw_rad: state.yaw_rad,
                }
                .to_local(other.pose.position);
                let rear_end = kind == InfractionKind::CollisionVehicle
                    && ahead.x > self.ego_length_m / 4.0
                    && ahead.y.abs() < (self.ego_width_m + other.width_m) / 2.0
                    && wrap_angle(other.pose.yaw_rad - state.yaw_rad).abs()
                        < std::f64::consts::FRAC_PI_4;
                add(&mut self.events, kind, Some(other.id.clone()), rear_end);
            }
        }

        // Red lights: the front bumper crossing a stop line while its signal is red.
        let front_s = progress.s_m + self.ego_length_m / 2.0;
        if let Some(previous) = self.previous_front_s {
            for signal in signals {
                let red = matches!(signal.state, LightState::Red | LightState::RedYellow);
                if red && previous < signal.stop_s_m && front_s >= signal.stop_s_m {
                    let s = &signal.signal;
                    add(
                        &mut self.events,
                        InfractionKind::RedLight,
                        Some(format!("{}#{}", s.tls_id, s.link_index)),
                        false,
                    );
                }
            }
        }
        self.previous_front_s = Some(front_s.max(self.previous_front_s.unwrap_or(f64::MIN)));

        // Outside the lanes: distance driven farther than w/2 + 1.3 m from the route's lane centre.
        if let Some(previous) = self.previous_position {
            let step = previous.distance(position);
            self.distance_m += step;
            let lane_half = route.points[progress.index].lane_width_m / 2.0;
            if progress.lateral_m > lane_half + OUTSIDE_LANE_MARGIN_M {
                self.outside_m += step;
            }
        }
        self.previous_position = Some(position);
        self.progress_s = self.progress_s.max(progress.s_m);

        // Episode ends.
        let speed = state.speed_mps().abs();
        if speed < BLOCKED_SPEED_MPS {
            let since = *self.standing_since_s.get_or_insert(time_s);
            if time_s - since > self.limits.blocked_after_s {
                add(&mut self.events, InfractionKind::Blocked, None, false);
                self.end = Some(EpisodeEnd::Blocked);
            }
        } else {
            self.standing_since_s = None;
        }
        if self.end.is_none() && progress.lateral_m > ROUTE_DEVIATION_M {
            add(
                &mut self.events,
                InfractionKind::RouteDeviation,
                None,
                false,
            );
            self.end = Some(EpisodeEnd::RouteDeviation);
        }
        let end_point = route.points.last().map_or(position, |p| p.position);
        self.goal_distance_m = end_point.distance(position);
        if self.end.is_none()
            && self.progress_s >= self.route_length_m - 1.0
            && self.goal_distance_m < 10.0
        {
            self.end = Some(EpisodeEnd::Completed);
        }
        let timeout =
            self.limits.timeout_base_s + self.limits.timeout_s_per_m * self.route_length_m;
        if self.end.is_none() && time_s > timeout {
            add(&mut self.events, InfractionKind::RouteTimeout, None, false);
            self.end = Some(EpisodeEnd::RouteTimeout);
        }
        &self.events[first_new..]
    }

    /// The scores as of now.
    pub fn scores(&self) -> Scores {
        let mut rc = (100.0 * self.progress_s / self.route_length_m.max(1e-9)).clamp(0.0, 100.0);
        // Reaching the end completes the route; above 99 % within 10 m of the goal counts as the
        // whole route too (leaderboard).
        if self.end == Some(EpisodeEnd::Completed) || (rc >= 99.0 && self.goal_distance_m < 10.0) {
            rc = 100.0;
        }
        let outside_pct = if self.distance_m > 0.0 {
            100.0 * self.outside_m / self.distance_m
        } else {
            0.0
        };
        let penalty: f64 = self
            .events
            .iter()
            .map(|e| e.kind.penalty())
            .product::<f64>()
            * (1.0 - outside_pct / 100.0);
        Scores {
            route_completion: rc,
            infraction_penalty: penalty,
            driving_score: rc * penalty,
            outside_lane_pct: outside_pct,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::{RoadOption, RoutePoint};

    fn straight_route() -> EgoRoute {
        let points = (0..=200)
            .map(|i| RoutePoint {
                position: Vec2::new(i as f64, 0.0),
                yaw_rad: 0.0,
                s_m: i as f64,
                lane_id: "a_0".into(),
                lane_width_m: 3.5,
                speed_limit_mps: 13.9,
                option: RoadOption::LaneFollow,
                in_junction: false,
            })
            .collect();
        EgoRoute {
            edges: vec!["a".into()],
            points,
            signals: Vec::new(),
            left_turns: 0,
            right_turns: 0,
        }
    }

    fn ego_at(x_m: f64) -> (VehicleState, RouteProgress) {
        let state = VehicleState {
            position_m: Vec2::new(x_m, 0.0),
            yaw_rad: 0.0,
            velocity_body_mps: Vec2::new(0.0, 0.0),
            yaw_rate_rad_per_s: 0.0,
            accel_body_mps2: Vec2::new(0.0, 0.0),
            steer_angle_rad: 0.0,
            gear: 1,
            engine_rpm: 800.0,
        };
        let progress = RouteProgress {
            index: x_m.round() as usize,
            s_m: x_m,
            lateral_m: 0.0,
        };
        (state, progress)
    }

    /// A car whose box overlaps the rear of an ego standing at `x_m`.
    fn car_behind(id: &str, x_m: f64) -> NearbyActor {
        NearbyActor {
            kind: ActorKind::Vehicle,
            id: id.into(),
            type_id: "car".into(),
            lane_id: "a_0".into(),
            pose: Pose2 {
                position: Vec2::new(x_m - 4.5, 0.0),
                yaw_rad: 0.0,
            },
            speed_mps: 3.0,
            accel_mps2: 0.0,
            length_m: 4.5,
            width_m: 1.8,
            height_m: 1.5,
            braking: false,
            blinker_left: false,
            blinker_right: false,
        }
    }

    fn collisions(monitor: &InfractionMonitor) -> usize {
        monitor
            .events()
            .iter()
            .filter(|e| e.kind == InfractionKind::CollisionVehicle)
            .count()
    }

    /// A pedestrian walking into the ego is the leaderboard's pedestrian collision: penalty
    /// 0.5, the largest of its collisions.
    #[test]
    fn a_pedestrian_hit_is_a_pedestrian_collision_at_half_the_score() {
        let route = straight_route();
        let mut monitor = InfractionMonitor::new(&route, 4.9, 2.1, EpisodeLimits::default());
        let (state, progress) = ego_at(50.0);
        let walker = NearbyActor {
            kind: ActorKind::Pedestrian,
            id: "ped.4".into(),
            length_m: 0.215,
            width_m: 0.478,
            height_m: 1.72,
            pose: Pose2 {
                position: Vec2::new(52.3, 0.5),
                yaw_rad: 1.5,
            },
            ..car_behind("unused", 0.0)
        };
        monitor.update(
            0.0,
            &state,
            progress,
            &route,
            std::slice::from_ref(&walker),
            &[],
        );
        let events = monitor.events();
        assert_eq!(events.len(), 1);
        assert_eq!(events[0].kind, InfractionKind::CollisionPedestrian);
        assert_eq!(events[0].other.as_deref(), Some("ped.4"));
        assert_eq!(monitor.scores().infraction_penalty, 0.5);
    }

    /// The leaderboard's rules: a standing ego that one car after another drives into, for a
    /// whole minute, has one collision; once it has driven away, a new one counts; one car in
    /// contact for seconds is one collision.
    #[test]
    fn collisions_count_once_per_vehicle_and_place_as_the_leaderboard_counts_them() {
        let route = straight_route();
        let mut monitor = InfractionMonitor::new(&route, 4.9, 2.1, EpisodeLimits::default());
        let (state, progress) = ego_at(50.0);
        let mut time_s = 0.0;
        for hit in 0..20 {
            // Each car stays in contact for 2 s, then the next one, 1 s later.
            let car = car_behind(&format!("bg.{hit}"), 50.0);
            for _ in 0..40 {
                monitor.update(
                    time_s,
                    &state,
                    progress,
                    &route,
                    std::slice::from_ref(&car),
                    &[],
                );
                time_s += 0.05;
            }
            for _ in 0..20 {
                monitor.update(time_s, &state, progress, &route, &[], &[]);
                time_s += 0.05;
            }
        }
        assert_eq!(collisions(&monitor), 1);
        // 2 m on, within 3 m of that place: nothing new.
        let (state, progress) = ego_at(52.0);
        monitor.update(
            time_s,
            &state,
            progress,
            &route,
            &[car_behind("bg.x", 52.0)],
            &[],
        );
        assert_eq!(collisions(&monitor), 1);
        // 10 m on, the earlier place is forgotten: a new collision.
        time_s += 0.05;
        let (state, progress) = ego_at(60.0);
        monitor.update(
            time_s,
            &state,
            progress,
            &route,
            &[car_behind("bg.y", 60.0)],
            &[],
        );
        assert_eq!(collisions(&monitor), 2);
        let last = monitor.events().last().unwrap();
        assert_eq!(last.other.as_deref(), Some("bg.y"));
        assert_eq!(last.position, Vec2::new(60.0, 0.0));
    }
}
