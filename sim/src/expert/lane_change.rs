//! The expert's lane changes: the route's changes wait for a gap in the lane they go into,
//! watching the lanes they cross and those that lead into them from behind, until the ego's
//! side reaches into the target lane (the change is then committed).

use std::collections::{BTreeMap, BTreeSet};

use super::{Expert, STANDING_MPS};
use crate::driver::Observation;
use crate::geometry::{Vec2, signed_offset_from_polyline, wrap_angle};
use crate::road_map::{LaneKind, RoadMap};
use crate::route::{EgoRoute, LANE_CHANGE_BLEND_START, RoadOption, RoutePoint};
use crate::scene::NearbyActor;

/// Gap acceptance of a lane change: a clear gap of this, plus the vehicle behind's headway,
/// plus what it closes in `LANE_CHANGE_CLOSING_S` (ahead: what the ego closes).
const LANE_CHANGE_MIN_GAP_M: f64 = 3.0;
const LANE_CHANGE_HEADWAY_S: f64 = 1.0;
const LANE_CHANGE_CLOSING_S: f64 = 2.0;
/// A vehicle behind that stands (slower than `STANDING_MPS`) this far or more from the ego's
/// rear needs no more gap: it waits for the ego, which would otherwise wait for it (a queue on
/// a roundabout's ring). SUMO's drivers stand 2.5 m (their minGap) behind what they wait for.
const LANE_CHANGE_MIN_GAP_STANDING_M: f64 = 2.0;
/// How far upstream of a lane change's target lane the vehicles behind are watched (through
/// the lanes and junction lanes that lead into it), m: a highway's cars behind a ramp that
/// merges into it are still on the edge before.
pub(super) const UPSTREAM_WATCH_M: f64 = 150.0;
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

impl Expert {
    /// Where the ego must wait (its centre's arc length) before the route's next lane change,
    /// when the lane it changes into has no gap for it; `None` when there is no change within
    /// `within_m`, the gap is there, or the ego's body has already reached into that lane (the
    /// change is then committed: the forecast guards it). Until then a gap that closes stops
    /// the ego where it is, still inside its lane.
    pub(super) fn lane_change_hold_s(&self, obs: &Observation<'_>, within_m: f64) -> Option<f64> {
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
}

/// The route's lane changes, as the lane each leaves and the lane it goes into (its first and
/// last points' lanes).
pub(super) fn lane_changes(route: &EgoRoute) -> Vec<(&str, &str)> {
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
pub(super) struct LaneChangeWatch {
    /// The lanes of the edge it moves over after leaving its own: the target lane, and those
    /// between (a change two lanes over crosses one).
    crossed: BTreeSet<String>,
    /// The lanes and junction lanes that lead into a crossed lane, within the watched
    /// distance of its start (never the route's own lanes).
    upstream: BTreeSet<String>,
}

/// What each of the route's lane changes watches, by its target lane: the lanes it crosses,
/// and the lanes (and junction lanes) that lead into them within `within_m` of their start.
pub(super) fn watch_of_lane_changes(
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
    /// or coming into it from the highway's `h_1` is in its way as much as one in `m_2`.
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
