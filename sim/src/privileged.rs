//! The privileged observation: what a planner that reads no sensor sees each step (PlanT's
//! object-level input). The next signal on the route and its distance, the nearest road users
//! as boxes in the ego frame, the route ahead and the lane's speed limit. The recorder writes
//! it to every episode and the policy driver sends it, so a shard sample and a policy
//! observation hold the same values.

use crate::Pose2;
use crate::driver::Observation;
use crate::geometry::{Vec2, wrap_angle};
use crate::parked::PARKED_PREFIX;
use crate::scene::{ActorKind, LightState, NearbyActor};

/// Road users within this distance of the ego's centre are listed, m.
pub const ACTOR_RADIUS_M: f64 = 50.0;
/// At most this many road users are listed (the nearest): the rows of the samples' array.
pub const MAX_ACTORS: usize = mvdata_schemas::privileged::ACTOR_ROWS;
/// Signals farther than this along the route are not reported, m.
pub const LIGHT_RANGE_M: f64 = 100.0;
/// Dense route points listed (1 m apart, from the one nearest the ego).
pub const ROUTE_POINTS: usize = 64;

/// The state of the signal the ego obeys next, as numbers (`light_state`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum LightCode {
    /// No signal within `LIGHT_RANGE_M` along the route.
    None = 0,
    /// Green, or a signal that is off (the expert drives on through both).
    Green = 1,
    Yellow = 2,
    /// Red, or red-yellow (not yet allowed to go).
    Red = 3,
}

impl LightCode {
    pub fn of(state: LightState) -> LightCode {
        match state {
            LightState::Green | LightState::Off => LightCode::Green,
            LightState::Yellow => LightCode::Yellow,
            LightState::Red | LightState::RedYellow => LightCode::Red,
        }
    }
}

/// What a listed road user is (`kind` in the actor rows).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TokenKind {
    /// A vehicle of the traffic, moving or standing.
    Vehicle = 1,
    /// A car parked along the kerb.
    Parked = 2,
    Pedestrian = 3,
}

impl TokenKind {
    pub fn of(actor: &NearbyActor) -> TokenKind {
        match actor.kind {
            ActorKind::Pedestrian => TokenKind::Pedestrian,
            ActorKind::Vehicle if is_parked(&actor.id) => TokenKind::Parked,
            ActorKind::Vehicle => TokenKind::Vehicle,
        }
    }
}

/// Whether a vehicle id is a parked car's (a town's kerb-side cars, or one a test parked).
fn is_parked(id: &str) -> bool {
    id.starts_with(PARKED_PREFIX) || id.starts_with("parked.")
}

/// One road user in the ego frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorToken {
    pub id: String,
    /// Box centre, ego frame (x forward, y left), m.
    pub position_ego_m: Vec2,
    /// Heading relative to the ego's, in (-pi, pi], rad.
    pub yaw_rad: f64,
    pub speed_mps: f64,
    pub length_m: f64,
    pub width_m: f64,
    pub kind: TokenKind,
    pub braking: bool,
}

/// One step's privileged observation.
#[derive(Debug, Clone, PartialEq)]
pub struct Privileged {
    pub light: LightCode,
    /// From the front bumper to the signal's stop line along the route, at least 0;
    /// `LIGHT_RANGE_M` when there is none, m.
    pub light_distance_m: f64,
    /// Nearest first (ties by id), at most `MAX_ACTORS`, within `ACTOR_RADIUS_M`.
    pub actors: Vec<ActorToken>,
    /// The next dense route points, ego frame, at most `ROUTE_POINTS`.
    pub route_ego_m: Vec<Vec2>,
    /// The speed limit of the lane at the route point nearest the ego, m/s.
    pub speed_limit_mps: f64,
}

/// The privileged observation of a step, for an ego of length `length_m`.
pub fn observe(obs: &Observation<'_>, length_m: f64) -> Privileged {
    let position = obs.state.position_m;
    let yaw = obs.state.yaw_rad;
    let ego = Pose2 {
        position,
        yaw_rad: yaw,
    };
    let front_s = obs.progress.s_m + length_m / 2.0;
    // The signal the ego obeys next: the first on the route whose stop line its front has not
    // passed by more than half a metre (as the expert and `/traffic_lights` take it).
    let next = obs
        .signals
        .iter()
        .filter(|s| s.stop_s_m >= front_s - 0.5)
        .min_by(|a, b| a.stop_s_m.total_cmp(&b.stop_s_m))
        .filter(|s| s.stop_s_m - front_s <= LIGHT_RANGE_M);
    let (light, light_distance_m) = match next {
        Some(s) => (LightCode::of(s.state), (s.stop_s_m - front_s).max(0.0)),
        None => (LightCode::None, LIGHT_RANGE_M),
    };
    let mut near: Vec<(f64, &NearbyActor)> = obs
        .nearby
        .iter()
        .map(|a| (a.pose.position.distance(position), a))
        .filter(|(d, _)| *d <= ACTOR_RADIUS_M)
        .collect();
    near.sort_by(|(da, a), (db, b)| da.total_cmp(db).then_with(|| a.id.cmp(&b.id)));
    let actors = near
        .into_iter()
        .take(MAX_ACTORS)
        .map(|(_, a)| ActorToken {
            id: a.id.clone(),
            position_ego_m: ego.to_local(a.pose.position),
            yaw_rad: wrap_angle(a.pose.yaw_rad - yaw),
            speed_mps: a.speed_mps,
            length_m: a.length_m,
            width_m: a.width_m,
            kind: TokenKind::of(a),
            braking: a.braking,
        })
        .collect();
    let points = &obs.route.points;
    let here = obs.progress.index.min(points.len().saturating_sub(1));
    Privileged {
        light,
        light_distance_m,
        actors,
        route_ego_m: points[here..]
            .iter()
            .take(ROUTE_POINTS)
            .map(|p| ego.to_local(p.position))
            .collect(),
        speed_limit_mps: points.get(here).map_or(0.0, |p| p.speed_limit_mps),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Vehicle;
    use crate::road_map::SignalRef;
    use crate::route::EgoRoute;
    use crate::route_tracker::RouteProgress;
    use crate::scene::RouteSignalState;

    /// The probe's straight road, its limit 13.9 m/s for the first 100 m and 8.3 m/s after.
    fn straight_route(length_m: usize) -> EgoRoute {
        let mut route = crate::probe::straight_route(length_m, 13.9);
        for p in route.points.iter_mut().filter(|p| p.s_m >= 100.0) {
            p.speed_limit_mps = 8.3;
        }
        route
    }

    fn actor(id: &str, kind: ActorKind, x: f64, y: f64, yaw_rad: f64) -> NearbyActor {
        NearbyActor {
            kind,
            id: id.into(),
            type_id: "t".into(),
            lane_id: "e_0".into(),
            pose: Pose2 {
                position: Vec2::new(x, y),
                yaw_rad,
            },
            speed_mps: 3.0,
            accel_mps2: 0.0,
            length_m: 4.5,
            width_m: 1.8,
            height_m: 1.5,
            braking: id == "lead",
            blinker_left: false,
            blinker_right: false,
        }
    }

    fn signal(stop_s_m: f64, state: LightState) -> RouteSignalState {
        RouteSignalState {
            signal: SignalRef {
                tls_id: "j".into(),
                link_index: 0,
            },
            stop_s_m,
            state,
        }
    }

    /// An ego at x = 10 on a straight route along +x, heading +x, 4 m long (front at 12).
    fn observe_at(nearby: &[NearbyActor], signals: &[RouteSignalState]) -> Privileged {
        let route = straight_route(200);
        let state = Vehicle::new(
            mvdata_schemas::catalogue().first().unwrap(),
            Vec2::new(10.0, 0.0),
            0.0,
        )
        .state();
        let obs = Observation {
            step: 0,
            time_s: 0.0,
            state: &state,
            route: &route,
            progress: RouteProgress {
                index: 10,
                s_m: 10.0,
                lateral_m: 0.0,
            },
            nearby,
            signals,
            lights: None,
        };
        observe(&obs, 4.0)
    }

    #[test]
    fn the_next_signal_ahead_is_reported_with_its_distance_from_the_front_bumper() {
        // Passed (front at 12, line at 11), then red at 42, then green at 60.
        let signals = [
            signal(11.0, LightState::Green),
            signal(60.0, LightState::Green),
            signal(42.0, LightState::Red),
        ];
        let p = observe_at(&[], &signals);
        assert_eq!(p.light, LightCode::Red);
        assert!((p.light_distance_m - 30.0).abs() < 1e-9);
        // Within half a metre past the line it still governs, at distance 0.
        let p = observe_at(&[], &[signal(11.7, LightState::Yellow)]);
        assert_eq!((p.light, p.light_distance_m), (LightCode::Yellow, 0.0));
        // Beyond 100 m: none, at 100.
        let p = observe_at(&[], &[signal(113.0, LightState::Red)]);
        assert_eq!(
            (p.light, p.light_distance_m),
            (LightCode::None, LIGHT_RANGE_M)
        );
        let p = observe_at(&[], &[signal(111.0, LightState::RedYellow)]);
        assert_eq!((p.light, p.light_distance_m), (LightCode::Red, 99.0));
        assert_eq!(LightCode::of(LightState::Off), LightCode::Green);
    }

    #[test]
    fn actors_are_the_nearest_within_50_m_in_the_ego_frame_with_their_kind() {
        let nearby = [
            actor("far", ActorKind::Vehicle, 70.0, 0.0, 0.0),
            actor("lead", ActorKind::Vehicle, 30.0, 0.0, 0.1),
            actor("ped", ActorKind::Pedestrian, 12.0, 4.0, 1.5),
            actor("parked.kerb.3", ActorKind::Vehicle, 5.0, -3.0, 0.0),
        ];
        let p = observe_at(&nearby, &[]);
        let ids: Vec<&str> = p.actors.iter().map(|a| a.id.as_str()).collect();
        assert_eq!(ids, ["ped", "parked.kerb.3", "lead"]);
        let kinds: Vec<TokenKind> = p.actors.iter().map(|a| a.kind).collect();
        assert_eq!(
            kinds,
            [TokenKind::Pedestrian, TokenKind::Parked, TokenKind::Vehicle]
        );
        let lead = &p.actors[2];
        assert!((lead.position_ego_m - Vec2::new(20.0, 0.0)).norm() < 1e-9);
        assert!((lead.yaw_rad - 0.1).abs() < 1e-9);
        assert!(lead.braking && !p.actors[0].braking);
        // Behind and to the right of the ego.
        assert!((p.actors[1].position_ego_m - Vec2::new(-5.0, -3.0)).norm() < 1e-9);
        // At most 32, the nearest.
        let crowd: Vec<NearbyActor> = (0..40)
            .map(|i| actor(&format!("v{i:02}"), ActorKind::Vehicle, 10.0, i as f64, 0.0))
            .collect();
        let p = observe_at(&crowd, &[]);
        assert_eq!(p.actors.len(), MAX_ACTORS);
        assert_eq!(p.actors.last().unwrap().id, "v31");
    }

    #[test]
    fn the_route_runs_ahead_from_the_nearest_point_with_the_lanes_limit() {
        let p = observe_at(&[], &[]);
        assert_eq!(p.route_ego_m.len(), ROUTE_POINTS);
        assert!((p.route_ego_m[0] - Vec2::new(0.0, 0.0)).norm() < 1e-9);
        assert!((p.route_ego_m[ROUTE_POINTS - 1].x - 63.0).abs() < 1e-9);
        assert!((p.speed_limit_mps - 13.9).abs() < 1e-12);
    }
}
