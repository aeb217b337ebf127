//! The road map: a plain-Rust snapshot of the SUMO network taken once per episode (lanes and
//! their connections, lane markings, junction shapes, traffic-light stop lines, boundary).
//! It carries no FFI types, so sensors, the expert and recording read it freely.

use std::collections::{BTreeMap, BTreeSet};

use serde::{Deserialize, Serialize};

use crate::geometry::{Vec2, offset_polyline};

/// Turn direction of a connection, as SUMO classifies it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Turn {
    Straight,
    Left,
    Right,
    PartialLeft,
    PartialRight,
    TurnAround,
    Invalid,
}

impl Turn {
    pub fn parse(sumo: &str) -> Turn {
        match sumo {
            "s" => Turn::Straight,
            "l" => Turn::Left,
            "r" => Turn::Right,
            "L" => Turn::PartialLeft,
            "R" => Turn::PartialRight,
            "t" => Turn::TurnAround,
            _ => Turn::Invalid,
        }
    }
}

/// A connection from the end of one lane to the start of another, through the junction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaneLink {
    pub to_lane: String,
    /// The first internal (junction) lane of the connection; empty when there is none.
    pub via_lane: String,
    pub turn: Turn,
    /// The traffic light and signal index controlling the connection, if any.
    pub signal: Option<SignalRef>,
    /// The longest the signal keeps the connection closed at a time in its light's program,
    /// s (0 without a signal; infinite when it never opens).
    #[serde(default)]
    pub longest_red_s: f64,
}

/// A traffic light's signal: the light's id and the index into its state string.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SignalRef {
    pub tls_id: String,
    pub link_index: usize,
}

/// One lane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Lane {
    pub id: String,
    pub edge_id: String,
    /// 0 is the rightmost lane of its edge.
    pub index: usize,
    /// Internal lanes are the paths through junctions.
    pub internal: bool,
    /// Centre line in driving direction.
    pub shape: Vec<Vec2>,
    pub width_m: f64,
    pub length_m: f64,
    pub speed_limit_mps: f64,
    /// The classes SUMO lets on the lane: none listed when every class may, and none listed
    /// either when no class may (a lane with `disallow="all"`), so [`Lane::allows`] reads
    /// `disallowed` too.
    pub allowed: Vec<String>,
    /// The classes SUMO keeps off the lane (none listed when every class may use it).
    pub disallowed: Vec<String>,
    pub links: Vec<LaneLink>,
}

/// What a lane is for, from the classes SUMO lets on it (an OpenStreetMap import keeps
/// footways, cycleways, bus lanes and tracks as lanes of their own).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LaneKind {
    /// Cars, vans or trucks may use it (whatever else may too).
    Road,
    /// Buses (or taxis), but no cars.
    Bus,
    /// Bicycles (or mopeds), but no motor vehicles.
    Bike,
    /// Rail vehicles only (tram, train, subway).
    Rail,
    /// Pedestrians only: a sidewalk, footway, or a junction's walking area or crossing.
    Sidewalk,
    /// A parking lane beside the kerb: only [`PARKING_CLASS`] may use it (our generated
    /// towns' convention), so no road user drives there; parked cars stand in it.
    Parking,
    /// No class may use it.
    Closed,
}

impl LaneKind {
    /// A lane vehicles drive on (road paint marks its edges).
    pub fn is_carriageway(self) -> bool {
        matches!(self, LaneKind::Road | LaneKind::Bus | LaneKind::Bike)
    }
}

/// The only SUMO class a parking lane allows (no vehicle of ours or SUMO's has it).
pub const PARKING_CLASS: &str = "custom1";

const ROAD_CLASSES: [&str; 3] = ["passenger", "delivery", "truck"];
const BUS_CLASSES: [&str; 3] = ["bus", "coach", "taxi"];
const BIKE_CLASSES: [&str; 2] = ["bicycle", "moped"];
const RAIL_CLASSES: [&str; 6] = [
    "tram",
    "rail_urban",
    "rail",
    "rail_electric",
    "rail_fast",
    "subway",
];

impl Lane {
    /// Whether vehicles of a SUMO vehicle class (`passenger`, `truck`, ...) may use the lane.
    pub fn allows(&self, vclass: &str) -> bool {
        !self.disallowed.iter().any(|c| c == vclass)
    }

    /// What the lane is for: from the classes it allows where SUMO lists them (a list of
    /// disallowed classes depends on the SUMO version's classes), else from those it keeps off.
    pub fn kind(&self) -> LaneKind {
        let open_to = |c: &str| {
            if self.allowed.is_empty() {
                self.allows(c)
            } else {
                self.allowed.iter().any(|a| a == c)
            }
        };
        let any = |classes: &[&str]| classes.iter().any(|c| open_to(c));
        if any(&ROAD_CLASSES) {
            LaneKind::Road
        } else if any(&BUS_CLASSES) {
            LaneKind::Bus
        } else if any(&BIKE_CLASSES) {
            LaneKind::Bike
        } else if any(&RAIL_CLASSES) {
            LaneKind::Rail
        } else if open_to("pedestrian") {
            LaneKind::Sidewalk
        } else if self.allowed.len() == 1 && self.allowed[0] == PARKING_CLASS {
            LaneKind::Parking
        } else {
            LaneKind::Closed
        }
    }

    /// A pedestrian crossing over a junction's road (SUMO names its edge `:<junction>_c<n>`).
    pub fn is_crossing(&self) -> bool {
        self.internal
            && self
                .edge_id
                .rsplit_once("_c")
                .is_some_and(|(_, n)| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    }
}

/// Style of a painted line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MarkingKind {
    Solid,
    Dashed,
}

/// Colour of a painted line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MarkingColor {
    White,
    Yellow,
}

/// A painted lane boundary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaneMarking {
    pub points: Vec<Vec2>,
    pub kind: MarkingKind,
    pub color: MarkingColor,
}

/// Where vehicles on a lane must stop for a signal: a segment across the lane's end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopLine {
    pub lane_id: String,
    pub signals: Vec<SignalRef>,
    pub left: Vec2,
    pub right: Vec2,
}

/// A junction's outline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Junction {
    pub id: String,
    pub shape: Vec<Vec2>,
}

/// The whole snapshot. Lanes, junctions and stop lines are sorted by id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoadMap {
    pub boundary_min: Vec2,
    pub boundary_max: Vec2,
    pub lanes: Vec<Lane>,
    pub junctions: Vec<Junction>,
    pub markings: Vec<LaneMarking>,
    pub stop_lines: Vec<StopLine>,
    /// Traffic light ids.
    pub traffic_lights: Vec<String>,
    /// Normal edge id -> (from junction, to junction).
    #[serde(default)]
    pub edge_junctions: BTreeMap<String, (String, String)>,
}

/// What a road map is built from: the network as the traffic adapter reads it. Lane markings
/// and stop lines are derived from it.
#[derive(Debug, Clone, Default)]
pub struct RoadParts {
    pub boundary_min: Vec2,
    pub boundary_max: Vec2,
    /// Every lane, internal ones included, sorted by id.
    pub lanes: Vec<Lane>,
    /// Normal junctions, sorted by id.
    pub junctions: Vec<Junction>,
    /// Normal edge id -> (from junction, to junction).
    pub edge_junctions: BTreeMap<String, (String, String)>,
    /// (from lane, to lane) -> the signals controlling that connection.
    pub signals: BTreeMap<(String, String), Vec<SignalRef>>,
    /// Traffic light ids, sorted.
    pub traffic_lights: Vec<String>,
}

impl RoadMap {
    /// The road map of a network's parts, with its markings and stop lines.
    pub fn build(parts: RoadParts) -> RoadMap {
        let markings = markings(&parts.lanes, &parts.edge_junctions);
        let stop_lines = stop_lines(&parts.lanes, &parts.signals);
        RoadMap {
            boundary_min: parts.boundary_min,
            boundary_max: parts.boundary_max,
            lanes: parts.lanes,
            junctions: parts.junctions,
            markings,
            stop_lines,
            traffic_lights: parts.traffic_lights,
            edge_junctions: parts.edge_junctions,
        }
    }

    /// A lane by id (binary search: lanes are sorted).
    pub fn lane(&self, id: &str) -> Option<&Lane> {
        self.lanes
            .binary_search_by(|l| l.id.as_str().cmp(id))
            .ok()
            .map(|i| &self.lanes[i])
    }

    /// The lanes of an edge that vehicles of `vclass` may use, rightmost first.
    pub fn edge_lanes_for(&self, edge_id: &str, vclass: &str) -> Vec<&Lane> {
        let mut lanes = self.edge_lanes(edge_id);
        lanes.retain(|l| l.allows(vclass));
        lanes
    }

    /// The lanes of a normal edge, rightmost first.
    pub fn edge_lanes(&self, edge_id: &str) -> Vec<&Lane> {
        let mut lanes: Vec<&Lane> = self.lanes.iter().filter(|l| l.edge_id == edge_id).collect();
        lanes.sort_by_key(|l| l.index);
        lanes
    }

    /// Whether a point lies inside the network's bounding box (with a tolerance).
    pub fn contains(&self, p: Vec2, tolerance_m: f64) -> bool {
        p.x >= self.boundary_min.x - tolerance_m
            && p.y >= self.boundary_min.y - tolerance_m
            && p.x <= self.boundary_max.x + tolerance_m
            && p.y <= self.boundary_max.y + tolerance_m
    }
}

/// Lines of every normal edge's carriageway (its road, bus and bike lanes; sidewalks and
/// tracks carry no paint): solid white at the right edge of the road, dashed white between lanes
/// of one kind and direction, solid white between a road lane and a bus or bike lane, solid
/// yellow at the centre of a two-way road (solid white on a one-way road's left edge).
fn markings(lanes: &[Lane], edges: &BTreeMap<String, (String, String)>) -> Vec<LaneMarking> {
    let pairs: BTreeSet<(&str, &str)> = edges
        .values()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let mut by_edge: BTreeMap<&str, Vec<&Lane>> = BTreeMap::new();
    for lane in lanes
        .iter()
        .filter(|l| !l.internal && l.kind().is_carriageway())
    {
        by_edge.entry(&lane.edge_id).or_default().push(lane);
    }
    let mut out = Vec::new();
    for (edge, mut edge_lanes) in by_edge {
        edge_lanes.sort_by_key(|l| l.index);
        let two_way = edges
            .get(edge)
            .is_some_and(|(from, to)| pairs.contains(&(to.as_str(), from.as_str())));
        for (i, lane) in edge_lanes.iter().enumerate() {
            if i == 0 {
                out.push(LaneMarking {
                    points: offset_polyline(&lane.shape, -lane.width_m / 2.0),
                    kind: MarkingKind::Solid,
                    color: MarkingColor::White,
                });
            }
            let (kind, color) = match (edge_lanes.get(i + 1), two_way) {
                (Some(next), _) if next.kind() == lane.kind() => {
                    (MarkingKind::Dashed, MarkingColor::White)
                }
                (Some(_), _) => (MarkingKind::Solid, MarkingColor::White),
                (None, true) => (MarkingKind::Solid, MarkingColor::Yellow),
                (None, false) => (MarkingKind::Solid, MarkingColor::White),
            };
            // A two-way road's centre line is drawn once per direction, each half a line's
            // width inside its own side, so the two coincide closely enough to read as one.
            out.push(LaneMarking {
                points: offset_polyline(&lane.shape, lane.width_m / 2.0),
                kind,
                color,
            });
        }
    }
    out
}

/// A stop line across the end of every vehicle lane whose connections are signalised.
fn stop_lines(
    lanes: &[Lane],
    signals: &BTreeMap<(String, String), Vec<SignalRef>>,
) -> Vec<StopLine> {
    let mut by_lane: BTreeMap<&str, BTreeSet<SignalRef>> = BTreeMap::new();
    for ((from, _), refs) in signals {
        by_lane
            .entry(from.as_str())
            .or_default()
            .extend(refs.iter().cloned());
    }
    let mut out = Vec::new();
    for (lane_id, refs) in by_lane {
        let Ok(i) = lanes.binary_search_by(|l| l.id.as_str().cmp(lane_id)) else {
            continue;
        };
        let lane = &lanes[i];
        // A crossing's or walking area's signal is the pedestrians' (their stop is the kerb).
        if matches!(
            lane.kind(),
            LaneKind::Sidewalk | LaneKind::Parking | LaneKind::Closed
        ) {
            continue;
        }
        let [.., a, b] = lane.shape.as_slice() else {
            continue;
        };
        let heading = (*b - *a).heading();
        let left = Vec2::new(-heading.sin(), heading.cos()) * (lane.width_m / 2.0);
        out.push(StopLine {
            lane_id: lane_id.to_owned(),
            signals: refs.into_iter().collect(),
            left: *b + left,
            right: *b - left,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lane(index: usize, y: f64, allowed: &[&str]) -> Lane {
        Lane {
            id: format!("e_{index}"),
            edge_id: "e".into(),
            index,
            internal: false,
            shape: vec![Vec2::new(0.0, y), Vec2::new(100.0, y)],
            width_m: 3.0,
            length_m: 100.0,
            speed_limit_mps: 13.89,
            allowed: allowed.iter().map(|c| c.to_string()).collect(),
            disallowed: vec![],
            links: vec![],
        }
    }

    /// A one-way street with a sidewalk, a bike lane and two road lanes: paint only on the
    /// carriageway, solid between the bike lane and the road, dashed between the road lanes.
    #[test]
    fn markings_follow_the_lane_kinds() {
        let lanes = vec![
            lane(0, 0.0, &["pedestrian"]),
            lane(1, 3.0, &["bicycle"]),
            lane(2, 6.0, &[]),
            lane(3, 9.0, &[]),
        ];
        let edges = BTreeMap::from([("e".to_owned(), ("a".to_owned(), "b".to_owned()))]);
        let lines: Vec<(f64, MarkingKind)> = markings(&lanes, &edges)
            .iter()
            .map(|m| (m.points[0].y, m.kind))
            .collect();
        assert_eq!(
            lines,
            [
                (1.5, MarkingKind::Solid),
                (4.5, MarkingKind::Solid),
                (7.5, MarkingKind::Dashed),
                (10.5, MarkingKind::Solid)
            ]
        );
    }
}
