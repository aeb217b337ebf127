//! Where other vehicles are forecast to go (by the expert, and by the traffic's check that
//! SUMO's vehicles do not drive into the ego): along the lane each one is on, and on through the
//! lane it leads to: the only one (a junction's internal lane always leads to one), or the turn
//! its blinker shows (straight on without one), so a car turning through a junction is forecast
//! round its turn, not straight on along its heading. A vehicle off its lane's centre-line
//! (changing lanes) or beyond what the map knows is rolled straight on from where its lanes
//! end.

use std::collections::BTreeMap;

use crate::Pose2;
use crate::geometry::{Vec2, arc_lengths, wrap_angle};
use crate::road_map::{RoadMap, Turn};
use crate::scene::NearbyActor;

/// A vehicle farther than this from its lane's centre-line is not forecast along it, m.
const ON_LANE_M: f64 = 1.5;
/// ... nor one heading more than this away from the lane's direction, rad.
const ALONG_LANE_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// Lanes followed on from the vehicle's own (a forecast of a few seconds crosses a junction).
const MAX_LANES_ON: usize = 4;

#[derive(Debug, Clone)]
struct LanePath {
    shape: Vec<Vec2>,
    /// The lanes it leads on to (the connection's first internal lane, or the lane after
    /// it), with their turns.
    next: Vec<(Turn, String)>,
}

/// Which way a vehicle's blinker says it turns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blinker {
    Left,
    Right,
    Off,
}

impl Blinker {
    /// From a vehicle's signals (both on is a hazard warning: no turn).
    pub fn of(left: bool, right: bool) -> Blinker {
        match (left, right) {
            (true, false) => Blinker::Left,
            (false, true) => Blinker::Right,
            _ => Blinker::Off,
        }
    }
}

impl LanePath {
    /// The lane a vehicle with `blinker` goes on to: the only one, else the one its blinker
    /// shows (straight on without a blinker).
    fn next(&self, blinker: Blinker) -> Option<&str> {
        if let [(_, only)] = self.next.as_slice() {
            return Some(only);
        }
        let shown = |turn: Turn| match blinker {
            // A U-turn shows the left blinker (SUMO's nets drive on the right).
            Blinker::Left => matches!(turn, Turn::Left | Turn::PartialLeft | Turn::TurnAround),
            Blinker::Right => matches!(turn, Turn::Right | Turn::PartialRight),
            Blinker::Off => turn == Turn::Straight,
        };
        self.next
            .iter()
            .find(|(turn, _)| shown(*turn))
            .map(|(_, id)| id.as_str())
    }
}

/// The centre-lines of a road map's carriageway lanes, by lane id.
#[derive(Debug, Clone, Default)]
pub struct LanePaths {
    lanes: BTreeMap<String, LanePath>,
}

/// A pose moved straight on along its heading by each of `distances_m`.
pub fn straight_on(pose: Pose2, distances_m: &[f64]) -> Vec<Pose2> {
    let heading = Vec2::from_heading(pose.yaw_rad);
    distances_m
        .iter()
        .map(|&d| Pose2 {
            position: pose.position + heading * d,
            yaw_rad: pose.yaw_rad,
        })
        .collect()
}

impl LanePaths {
    pub fn of(map: &RoadMap) -> LanePaths {
        let lanes = map
            .lanes
            .iter()
            .filter(|l| l.kind().is_carriageway() && l.shape.len() >= 2)
            .map(|l| {
                let next = l
                    .links
                    .iter()
                    .map(|link| {
                        let via = &link.via_lane;
                        let id = if via.is_empty() { &link.to_lane } else { via };
                        (link.turn, id.clone())
                    })
                    .collect();
                let path = LanePath {
                    shape: l.shape.clone(),
                    next,
                };
                (l.id.clone(), path)
            })
            .collect();
        LanePaths { lanes }
    }

    /// Where a vehicle is after each of `distances_m` (increasing): along its lanes as
    /// [`LanePaths::roll`] has it, or, off the lanes this knows, straight on along its heading.
    pub fn roll_vehicle(&self, vehicle: &NearbyActor, distances_m: &[f64]) -> Vec<Pose2> {
        let blinker = Blinker::of(vehicle.blinker_left, vehicle.blinker_right);
        self.roll(&vehicle.lane_id, vehicle.pose, blinker, distances_m)
            .unwrap_or_else(|| straight_on(vehicle.pose, distances_m))
    }

    /// The poses of a vehicle on `lane_id` at `pose` moved on by each of `distances_m`
    /// (increasing) along its lanes (turning where `blinker` says), keeping its offset from the
    /// centre-line and heading along them; `None` when the lane is unknown or the vehicle is not
    /// on it. Not moved on (a distance of 0), a vehicle is where it is, heading as it heads: one
    /// standing at an angle to its lane (stopped in the middle of a lane change) keeps the
    /// corner it puts into the next lane.
    pub fn roll(
        &self,
        lane_id: &str,
        pose: Pose2,
        blinker: Blinker,
        distances_m: &[f64],
    ) -> Option<Vec<Pose2>> {
        let lane = self.lanes.get(lane_id)?;
        let (segment, along_m, offset_m) = nearest(&lane.shape, pose.position)?;
        let a = lane.shape[segment];
        let b = lane.shape[segment + 1];
        let on_lane = offset_m.abs() <= ON_LANE_M
            && wrap_angle((b - a).heading() - pose.yaw_rad).abs() <= ALONG_LANE_RAD;
        if !on_lane {
            return None;
        }
        // The lanes ahead, from the vehicle's segment on, as one polyline.
        let mut points: Vec<Vec2> = lane.shape[segment..].to_vec();
        let mut id = lane.next(blinker);
        for _ in 0..MAX_LANES_ON {
            let Some(next) = id.and_then(|i| self.lanes.get(i)) else {
                break;
            };
            let joins = points
                .last()
                .is_some_and(|p| p.distance(next.shape[0]) < 1e-6);
            points.extend_from_slice(&next.shape[usize::from(joins)..]);
            id = next.next(blinker);
        }
        let s_m = arc_lengths(&points);
        let mut i = 0;
        Some(
            distances_m
                .iter()
                .map(|&d| {
                    if d <= 0.0 {
                        return pose;
                    }
                    let s = along_m + d;
                    while i + 2 < points.len() && s_m[i + 1] < s {
                        i += 1;
                    }
                    let (p, q) = (points[i], points[i + 1]);
                    let length = (s_m[i + 1] - s_m[i]).max(1e-9);
                    let dir = (q - p) * (1.0 / length);
                    // Past the last vertex: straight on along the last segment.
                    let on = s - s_m[i];
                    let left = Vec2::new(-dir.y, dir.x);
                    Pose2 {
                        position: p + dir * on + left * offset_m,
                        yaw_rad: dir.heading(),
                    }
                })
                .collect(),
        )
    }
}

/// The segment of `shape` nearest `p`: its index, how far along it the nearest point is and
/// `p`'s signed offset from it (left positive), m.
fn nearest(shape: &[Vec2], p: Vec2) -> Option<(usize, f64, f64)> {
    shape
        .windows(2)
        .enumerate()
        .map(|(i, w)| {
            let d = w[1] - w[0];
            let length = d.norm().max(1e-9);
            let dir = d * (1.0 / length);
            let along = (p - w[0]).dot(dir).clamp(0.0, length);
            let foot = w[0] + dir * along;
            let offset = (p - w[0]).dot(Vec2::new(-dir.y, dir.x));
            (i, along, offset, p.distance(foot))
        })
        .min_by(|a, b| a.3.total_cmp(&b.3))
        .map(|(i, along, offset, _)| (i, along, offset))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road_map::{Lane, LaneLink, RoadParts, Turn};

    fn lane(id: &str, internal: bool, shape: Vec<Vec2>, to: &[(Turn, &str)]) -> Lane {
        Lane {
            id: id.into(),
            edge_id: id.trim_end_matches("_0").into(),
            index: 0,
            internal,
            length_m: crate::geometry::polyline_length(&shape),
            shape,
            width_m: 3.2,
            speed_limit_mps: 13.9,
            allowed: Vec::new(),
            disallowed: Vec::new(),
            links: to
                .iter()
                .map(|&(turn, to)| LaneLink {
                    to_lane: to.into(),
                    via_lane: String::new(),
                    turn,
                    signal: None,
                    longest_red_s: 0.0,
                })
                .collect(),
        }
    }

    /// An approach from the west that goes on straight east through a junction, or turns left
    /// (a quarter circle of radius 10 m about (0, 10)) into the exit north.
    fn left_turn() -> LanePaths {
        let arc: Vec<Vec2> = (0..=8)
            .map(|k| {
                let a = -std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::FRAC_PI_2 / 8.0;
                Vec2::new(10.0 * a.cos(), 10.0 + 10.0 * a.sin())
            })
            .collect();
        let map = RoadMap::build(RoadParts {
            boundary_min: Vec2::new(-60.0, -10.0),
            boundary_max: Vec2::new(20.0, 60.0),
            lanes: vec![
                lane(
                    "in_0",
                    false,
                    vec![Vec2::new(-50.0, 0.0), Vec2::new(0.0, 0.0)],
                    &[(Turn::Straight, ":j_1_0"), (Turn::Left, ":j_0_0")],
                ),
                lane(":j_0_0", true, arc, &[(Turn::Left, "out_0")]),
                lane(
                    ":j_1_0",
                    true,
                    vec![Vec2::new(0.0, 0.0), Vec2::new(20.0, 0.0)],
                    &[],
                ),
                lane(
                    "out_0",
                    false,
                    vec![Vec2::new(10.0, 10.0), Vec2::new(10.0, 60.0)],
                    &[],
                ),
            ],
            ..RoadParts::default()
        });
        LanePaths::of(&map)
    }

    #[test]
    fn a_vehicle_in_a_turn_is_forecast_round_it_and_on_into_its_exit() {
        let paths = left_turn();
        let quarter_m = 10.0 * std::f64::consts::FRAC_PI_2;
        let start = Pose2 {
            position: Vec2::new(0.0, 0.0),
            yaw_rad: 0.0,
        };
        let poses = paths
            .roll(
                ":j_0_0",
                start,
                Blinker::Off,
                &[0.0, quarter_m / 2.0, quarter_m + 5.0],
            )
            .unwrap();
        // Halfway round the bend (the polyline's chords cut it by under 0.2 m), then 5 m up
        // the exit, heading north; straight on along the heading would be at (20.7, 0).
        let half = Vec2::new(10.0 * 0.5f64.sqrt(), 10.0 - 10.0 * 0.5f64.sqrt());
        assert!(poses[0].position.distance(start.position) < 1e-9);
        assert!(poses[1].position.distance(half) < 0.2, "{:?}", poses[1]);
        assert!(
            poses[2].position.distance(Vec2::new(10.0, 15.0)) < 0.2,
            "{:?}",
            poses[2]
        );
        assert!((poses[2].yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }

    #[test]
    fn a_vehicle_not_moved_on_is_where_and_as_it_stands() {
        let paths = left_turn();
        // 0.5 m left of the approach's centre-line, turned 0.17 rad across it (a lane change
        // stopped halfway).
        let across = Pose2 {
            position: Vec2::new(-20.0, 0.5),
            yaw_rad: 0.17,
        };
        let poses = paths
            .roll("in_0", across, Blinker::Off, &[0.0, 0.0, 5.0])
            .unwrap();
        assert_eq!(&poses[..2], &[across, across]);
        // Moved on, along the lane at the same offset.
        assert!(poses[2].position.distance(Vec2::new(-15.0, 0.5)) < 1e-9);
        assert!(poses[2].yaw_rad.abs() < 1e-12);
    }

    #[test]
    fn before_the_junction_the_blinker_says_which_way() {
        let paths = left_turn();
        let approach = Pose2 {
            position: Vec2::new(-10.0, 0.0),
            yaw_rad: 0.0,
        };
        let quarter_m = 10.0 * std::f64::consts::FRAC_PI_2;
        let at = [10.0 + quarter_m + 5.0];
        let left = paths.roll("in_0", approach, Blinker::Left, &at).unwrap();
        assert!(
            left[0].position.distance(Vec2::new(10.0, 15.0)) < 0.2,
            "{left:?}"
        );
        // No blinker: straight on through the junction and on past its end.
        let straight = paths.roll("in_0", approach, Blinker::Off, &at).unwrap();
        assert!(straight[0].position.distance(Vec2::new(at[0] - 10.0, 0.0)) < 1e-9);
        // A right blinker where no turn goes right: straight on from the approach's end.
        let right = paths.roll("in_0", approach, Blinker::Right, &at).unwrap();
        assert!(right[0].position.distance(Vec2::new(at[0] - 10.0, 0.0)) < 1e-9);
    }

    #[test]
    fn a_left_blinker_where_the_only_left_is_a_u_turn_takes_it() {
        // An approach east whose turns are straight on and a U-turn back west, 4 m to the left.
        let lanes = vec![
            lane(
                "in_0",
                false,
                vec![Vec2::new(-50.0, 0.0), Vec2::new(0.0, 0.0)],
                &[(Turn::Straight, "on_0"), (Turn::TurnAround, ":j_t_0")],
            ),
            lane(
                ":j_t_0",
                true,
                vec![
                    Vec2::new(0.0, 0.0),
                    Vec2::new(2.0, 2.0),
                    Vec2::new(0.0, 4.0),
                ],
                &[(Turn::TurnAround, "back_0")],
            ),
            lane(
                "on_0",
                false,
                vec![Vec2::new(0.0, 0.0), Vec2::new(50.0, 0.0)],
                &[],
            ),
            lane(
                "back_0",
                false,
                vec![Vec2::new(0.0, 4.0), Vec2::new(-50.0, 4.0)],
                &[],
            ),
        ];
        let paths = LanePaths::of(&RoadMap::build(RoadParts {
            lanes,
            ..RoadParts::default()
        }));
        let approach = Pose2 {
            position: Vec2::new(-10.0, 0.0),
            yaw_rad: 0.0,
        };
        let u_turn_m = 2.0 * 8f64.sqrt();
        let back = paths
            .roll("in_0", approach, Blinker::Left, &[10.0 + u_turn_m + 5.0])
            .unwrap();
        assert!(
            back[0].position.distance(Vec2::new(-5.0, 4.0)) < 1e-9,
            "{back:?}"
        );
        let on = paths.roll("in_0", approach, Blinker::Off, &[20.0]).unwrap();
        assert!(
            on[0].position.distance(Vec2::new(10.0, 0.0)) < 1e-9,
            "{on:?}"
        );
    }

    #[test]
    fn off_its_lane_or_beyond_the_map_a_vehicle_goes_straight_on() {
        let paths = left_turn();
        // Across the lane's direction, or 3 m beside it: not forecast along it.
        let across = Pose2 {
            position: Vec2::new(-20.0, 0.0),
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        assert!(paths.roll("in_0", across, Blinker::Off, &[5.0]).is_none());
        let beside = Pose2 {
            position: Vec2::new(-20.0, 3.0),
            yaw_rad: 0.0,
        };
        assert!(paths.roll("in_0", beside, Blinker::Off, &[5.0]).is_none());
        assert!(
            paths
                .roll("nowhere_0", beside, Blinker::Off, &[5.0])
                .is_none()
        );
        // The exit leads nowhere the map says: straight on past its end, keeping the
        // vehicle's offset of 1 m to the left.
        let on = Pose2 {
            position: Vec2::new(9.0, 50.0),
            yaw_rad: 1.6,
        };
        let poses = paths
            .roll("out_0", on, Blinker::Left, &[0.0, 30.0])
            .unwrap();
        assert!(poses[0].position.distance(Vec2::new(9.0, 50.0)) < 1e-9);
        assert!(poses[1].position.distance(Vec2::new(9.0, 80.0)) < 1e-9);
        assert!((poses[1].yaw_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}
