//! Which walks SUMO's pedestrian model can walk. SUMO's router joins two sidewalks when they
//! meet at a junction, but its striping model then needs a path between them through that
//! junction's walking areas and crossings, and when there is none it stops the whole
//! simulation (`Disconnected walk for person ...`): on SUMO's Ingolstadt, a walk from a
//! street's sidewalk to the other side's turns at the end where the two sidewalks' walking
//! areas are not joined. Such an error cannot be caught and stepped past: SUMO deletes the
//! event that moves every pedestrian when it throws. So a walk is checked before a person is
//! given it: every edge must have a sidewalk (where a street has none, SUMO's people walk in
//! the road, which ours do not), and every pair of consecutive edges must be joined on foot at
//! every junction they share (the model may turn at either).

use std::collections::{BTreeMap, BTreeSet, VecDeque};

use mvdata_sim::road_map::{LaneKind, RoadMap};

/// The pedestrian lanes of a map and how they join.
#[derive(Debug, Default)]
pub struct WalkNetwork {
    /// Every pedestrian lane's neighbours through a connection, either way.
    neighbours: BTreeMap<String, BTreeSet<String>>,
    /// Each edge's pedestrian lanes.
    edge_lanes: BTreeMap<String, Vec<String>>,
    /// Each edge with a sidewalk: its (from, to) junctions.
    ends: BTreeMap<String, (String, String)>,
}

impl WalkNetwork {
    /// The walk network of a map's pedestrian lanes (sidewalks, walking areas, crossings).
    pub fn new(map: &RoadMap) -> WalkNetwork {
        let walkable: BTreeSet<&str> = map
            .lanes
            .iter()
            .filter(|l| l.kind() == LaneKind::Sidewalk)
            .map(|l| l.id.as_str())
            .collect();
        let mut network = WalkNetwork::default();
        for lane in map
            .lanes
            .iter()
            .filter(|l| walkable.contains(l.id.as_str()))
        {
            network
                .edge_lanes
                .entry(lane.edge_id.clone())
                .or_default()
                .push(lane.id.clone());
            for link in &lane.links {
                for to in [&link.via_lane, &link.to_lane] {
                    if walkable.contains(to.as_str()) {
                        network.join(&lane.id, to);
                    }
                }
            }
        }
        network.ends = map
            .edge_junctions
            .iter()
            .filter(|(edge, _)| network.edge_lanes.contains_key(*edge))
            .map(|(edge, ends)| (edge.clone(), ends.clone()))
            .collect();
        network
    }

    fn join(&mut self, a: &str, b: &str) {
        self.neighbours
            .entry(a.to_owned())
            .or_default()
            .insert(b.to_owned());
        self.neighbours
            .entry(b.to_owned())
            .or_default()
            .insert(a.to_owned());
    }

    /// Whether a walk along these normal edges can be walked: at least one edge, each with a
    /// sidewalk, each consecutive pair sharing a junction and joined on foot at every junction
    /// the two share.
    pub fn can_walk(&self, edges: &[String]) -> bool {
        !edges.is_empty()
            && edges.iter().all(|e| self.ends.contains_key(e))
            && edges.windows(2).all(|pair| self.joined(&pair[0], &pair[1]))
    }

    fn joined(&self, a: &str, b: &str) -> bool {
        let (Some(a_ends), Some(b_ends)) = (self.ends.get(a), self.ends.get(b)) else {
            return false;
        };
        let shared: BTreeSet<&String> = [&a_ends.0, &a_ends.1]
            .into_iter()
            .filter(|j| *j == &b_ends.0 || *j == &b_ends.1)
            .collect();
        !shared.is_empty() && shared.iter().all(|j| self.joined_at(j, a, b))
    }

    /// Whether a pedestrian lane of edge `a` reaches one of edge `b` through the internal
    /// lanes (walking areas, crossings) of junction `junction` alone.
    fn joined_at(&self, junction: &str, a: &str, b: &str) -> bool {
        let inside = format!(":{junction}_");
        let targets: BTreeSet<&String> = self.edge_lanes.get(b).into_iter().flatten().collect();
        let mut seen: BTreeSet<&String> = BTreeSet::new();
        let mut queue: VecDeque<&String> = self.edge_lanes.get(a).into_iter().flatten().collect();
        while let Some(lane) = queue.pop_front() {
            for next in self.neighbours.get(lane).into_iter().flatten() {
                if targets.contains(next) {
                    return true;
                }
                if next.starts_with(&inside) && seen.insert(next) {
                    queue.push_back(next);
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_sim::geometry::Vec2;
    use mvdata_sim::road_map::{Lane, LaneLink, RoadParts, Turn};

    fn lane(id: &str, edge: &str, to: &[&str]) -> Lane {
        Lane {
            id: id.into(),
            edge_id: edge.into(),
            index: 0,
            internal: edge.starts_with(':'),
            shape: vec![Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0)],
            width_m: 2.0,
            length_m: 10.0,
            speed_limit_mps: 2.78,
            allowed: vec!["pedestrian".into()],
            disallowed: Vec::new(),
            links: to
                .iter()
                .map(|t| LaneLink {
                    to_lane: (*t).into(),
                    via_lane: String::new(),
                    turn: Turn::Straight,
                    signal: None,
                    longest_red_s: 0.0,
                })
                .collect(),
        }
    }

    /// A street `e` between junctions A (a dead end whose walking area joins both sides) and
    /// B (one walking area per side, no crossing), its reverse `-e`, and `f` leaving B from
    /// `e`'s side: Ingolstadt's Ringlerstrasse in small; and `g`, a road from B with no
    /// sidewalk.
    fn street() -> WalkNetwork {
        let mut road = lane("g_0", "g", &[]);
        road.allowed = vec!["passenger".into()];
        let lanes = vec![
            lane("e_0", "e", &[":B_w1_0"]),
            lane("-e_0", "-e", &[":A_w0_0"]),
            lane("f_0", "f", &[]),
            road,
            lane(":A_w0_0", ":A_w0", &["e_0"]),
            lane(":B_w0_0", ":B_w0", &["-e_0"]),
            lane(":B_w1_0", ":B_w1", &["f_0", "g_0"]),
        ];
        let edge_junctions = [
            ("e", "A", "B"),
            ("-e", "B", "A"),
            ("f", "B", "C"),
            ("g", "B", "D"),
        ]
        .into_iter()
        .map(|(e, from, to)| (e.to_owned(), (from.to_owned(), to.to_owned())))
        .collect();
        WalkNetwork::new(&RoadMap::build(RoadParts {
            boundary_min: Vec2::new(0.0, 0.0),
            boundary_max: Vec2::new(10.0, 10.0),
            lanes,
            junctions: Vec::new(),
            edge_junctions,
            signals: BTreeMap::new(),
            traffic_lights: Vec::new(),
        }))
    }

    fn walk(edges: &[&str]) -> Vec<String> {
        edges.iter().map(|e| (*e).to_owned()).collect()
    }

    #[test]
    fn a_walk_joined_at_its_one_shared_junction_can_be_walked() {
        let network = street();
        assert!(network.can_walk(&walk(&["e", "f"])));
        assert!(network.can_walk(&walk(&["f", "e"])), "walked the other way");
        assert!(network.can_walk(&walk(&["e"])), "one edge");
    }

    #[test]
    fn a_turn_between_two_sides_joined_at_one_end_only_is_refused() {
        let network = street();
        // e and -e share A (joined) and B (not joined): SUMO may turn at B.
        assert!(!network.can_walk(&walk(&["e", "-e"])));
        assert!(!network.can_walk(&walk(&["-e", "e"])));
    }

    #[test]
    fn edges_that_share_no_junction_or_are_unknown_are_refused() {
        let network = street();
        assert!(
            !network.can_walk(&walk(&["-e", "f"])),
            "only B shared, not joined"
        );
        assert!(!network.can_walk(&walk(&["e", "nowhere"])));
    }
}
