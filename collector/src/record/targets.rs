//! TransFuser++ target points: the route downsampled to keypoints at every road-option change
//! or every 50 m; the target is the next keypoint after popping those closer than 7.5 m.
//!
//! Commands are timed as TransFuser++'s autopilot times them (it buffers the commands because
//! "the correct command comes from the last cleared waypoint"): a keypoint carries the road
//! option of the stretch it starts, so the command is the option of the last keypoint passed
//! (the stretch the ego is on), and the next command is the target's (the stretch after it).
//! Before the first keypoint is passed both are lane follow.
//!
//! A lane change counts as one only where the path crosses between the lanes (the middle of
//! its edge, `LANE_CHANGE_BLEND_START` on for `LANE_CHANGE_BLEND_SHARE`), as CARLA's planner
//! labels its short lane-change segments; the rest of that edge is lane follow. (The route
//! marks the whole edge, which the expert uses to plan the change.)

use mvdata_sim::geometry::Vec2;
use mvdata_sim::route::{EgoRoute, LANE_CHANGE_BLEND_SHARE, LANE_CHANGE_BLEND_START, RoadOption};

/// Keypoints are at most this far apart along the route, m.
pub const KEYPOINT_SPACING_M: f64 = 50.0;
/// Keypoints closer than this to the ego are popped, m.
pub const POP_DISTANCE_M: f64 = 7.5;

/// One keypoint: position and the road option of the stretch it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint {
    pub position: Vec2,
    pub option: RoadOption,
}

/// Tracks the target points of an episode.
#[derive(Debug, Clone)]
pub struct TargetPlanner {
    keypoints: Vec<Keypoint>,
    next: usize,
}

impl TargetPlanner {
    pub fn new(route: &EgoRoute) -> TargetPlanner {
        let mut keypoints: Vec<Keypoint> = Vec::new();
        let mut last_s = f64::NEG_INFINITY;
        let mut last_option = None;
        for (p, option) in route.points.iter().zip(command_options(route)) {
            if Some(option) != last_option || p.s_m - last_s >= KEYPOINT_SPACING_M {
                keypoints.push(Keypoint {
                    position: p.position,
                    option,
                });
                last_s = p.s_m;
                last_option = Some(option);
            }
        }
        if let Some(end) = route.points.last()
            && keypoints.last().is_none_or(|k| k.position != end.position)
        {
            keypoints.push(Keypoint {
                position: end.position,
                option: RoadOption::LaneFollow,
            });
        }
        TargetPlanner { keypoints, next: 0 }
    }

    pub fn keypoints(&self) -> &[Keypoint] {
        &self.keypoints
    }

    /// Pops keypoints within 7.5 m of the ego (never the last one) and returns the targets
    /// and commands at the ego's position.
    pub fn update(&mut self, ego: Vec2) -> Targets {
        while self.next + 1 < self.keypoints.len()
            && self.keypoints[self.next].position.distance(ego) < POP_DISTANCE_M
        {
            self.next += 1;
        }
        let target = self.keypoints[self.next];
        let (command, next_command) = match self.next.checked_sub(1) {
            Some(passed) => (self.keypoints[passed].option, target.option),
            None => (RoadOption::LaneFollow, RoadOption::LaneFollow),
        };
        Targets {
            target: target.position,
            next: self.keypoints[(self.next + 1).min(self.keypoints.len() - 1)].position,
            command,
            next_command,
        }
    }
}

/// The road option of each route point as a command: a lane change's edge is lane follow
/// outside the stretch where the path crosses between the lanes.
fn command_options(route: &EgoRoute) -> Vec<RoadOption> {
    let points = &route.points;
    let is_change =
        |o: RoadOption| matches!(o, RoadOption::ChangeLaneLeft | RoadOption::ChangeLaneRight);
    let mut out: Vec<RoadOption> = points.iter().map(|p| p.option).collect();
    let mut i = 0;
    while i < points.len() {
        if !is_change(points[i].option) {
            i += 1;
            continue;
        }
        let end = (i..points.len())
            .take_while(|&j| points[j].option == points[i].option)
            .last()
            .unwrap_or(i);
        let (s0, s1) = (points[i].s_m, points[end].s_m);
        let from = s0 + LANE_CHANGE_BLEND_START * (s1 - s0);
        let to = from + LANE_CHANGE_BLEND_SHARE * (s1 - s0);
        for j in i..=end {
            if points[j].s_m < from || points[j].s_m > to {
                out[j] = RoadOption::LaneFollow;
            }
        }
        i = end + 1;
    }
    out
}

/// The route targets of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Targets {
    /// The target point and the one after it, world frame.
    pub target: Vec2,
    pub next: Vec2,
    /// The option of the stretch the ego is on (the last keypoint passed).
    pub command: RoadOption,
    /// The option of the stretch that starts at the target.
    pub next_command: RoadOption,
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_sim::route::RoutePoint;

    /// A route along x: 0-40 m lane follow, 40-60 m a left turn, then an edge with a lane
    /// change right.
    fn route() -> EgoRoute {
        let points = (0..=100)
            .map(|i| {
                let s = i as f64;
                let option = match s {
                    s if s < 40.0 => RoadOption::LaneFollow,
                    s if s < 60.0 => RoadOption::Left,
                    _ => RoadOption::ChangeLaneRight,
                };
                RoutePoint {
                    position: Vec2::new(s, 0.0),
                    yaw_rad: 0.0,
                    s_m: s,
                    lane_id: "a_0".into(),
                    lane_width_m: 3.5,
                    speed_limit_mps: 13.9,
                    option,
                    in_junction: false,
                }
            })
            .collect();
        EgoRoute {
            edges: vec!["a".into()],
            points,
            signals: Vec::new(),
            left_turns: 1,
            right_turns: 0,
        }
    }

    #[test]
    fn the_command_is_the_stretch_the_ego_is_on() {
        let mut planner = TargetPlanner::new(&route());
        // The ego drives along in 1 m steps, as keypoints are popped on the way.
        let mut driven = 0.0;
        let mut at = |p: &mut TargetPlanner, x: f64| {
            let mut t = p.update(Vec2::new(driven, 0.0));
            while driven < x {
                driven += 1.0;
                t = p.update(Vec2::new(driven, 0.0));
            }
            t
        };
        // Keypoints: 0 (follow), 40 (left), 60 (lane change right), 100 (the end).
        let start = at(&mut planner, 0.0);
        assert_eq!(start.target, Vec2::new(40.0, 0.0));
        assert_eq!(start.command, RoadOption::LaneFollow);
        assert_eq!(start.next_command, RoadOption::Left);
        // Inside the turn (the turn's keypoint is passed): the command is the turn's, not the
        // lane change that follows it.
        let turning = at(&mut planner, 45.0);
        assert_eq!(turning.target, Vec2::new(60.0, 0.0));
        assert_eq!(turning.command, RoadOption::Left);
        assert_eq!(turning.next_command, RoadOption::LaneFollow);
        // Approaching the lane change: the next command announces it; during it, it is the
        // command.
        let before = at(&mut planner, 62.0);
        assert_eq!(before.command, RoadOption::LaneFollow);
        assert_eq!(before.next_command, RoadOption::ChangeLaneRight);
        let changing = at(&mut planner, 80.0);
        assert_eq!(changing.command, RoadOption::ChangeLaneRight);
        assert_eq!(changing.next_command, RoadOption::LaneFollow);
    }

    #[test]
    fn a_lane_change_is_commanded_where_the_path_crosses_lanes() {
        // The lane change's edge is 60-100 m: the path crosses from 72 m (30 %) to 88 m.
        let planner = TargetPlanner::new(&route());
        let keys: Vec<(f64, RoadOption)> = planner
            .keypoints()
            .iter()
            .map(|k| (k.position.x, k.option))
            .collect();
        assert_eq!(
            keys,
            [
                (0.0, RoadOption::LaneFollow),
                (40.0, RoadOption::Left),
                (60.0, RoadOption::LaneFollow),
                (72.0, RoadOption::ChangeLaneRight),
                (89.0, RoadOption::LaneFollow),
                (100.0, RoadOption::LaneFollow),
            ]
        );
    }

    #[test]
    fn before_any_keypoint_is_passed_both_commands_are_lane_follow() {
        let mut planner = TargetPlanner::new(&route());
        // 10 m before the route's first point: nothing is popped yet.
        let t = planner.update(Vec2::new(-10.0, 0.0));
        assert_eq!(t.target, Vec2::new(0.0, 0.0));
        assert_eq!(
            (t.command, t.next_command),
            (RoadOption::LaneFollow, RoadOption::LaneFollow)
        );
    }
}
