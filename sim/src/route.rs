//! The ego route: a seeded random walk over the road map that passes junctions with left and
//! right turns, as a dense (1 m) centre-line with lane ids, speed limits and TransFuser++
//! road options, plus the traffic-light stop lines it crosses.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::{Result, RouteError};
use crate::geometry::{Vec2, arc_lengths, point_at, resample_n, wrap_angle};
use crate::road_map::{Lane, LaneLink, RoadMap, SignalRef, Turn};

/// Spacing of the dense route points, m (the TransFuser++ expert's dense route).
pub const ROUTE_SPACING_M: f64 = 1.0;

/// CARLA's RoadOption, as TransFuser++ stores commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum RoadOption {
    Left = 1,
    Right = 2,
    Straight = 3,
    LaneFollow = 4,
    ChangeLaneLeft = 5,
    ChangeLaneRight = 6,
}

/// One dense point of the route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoutePoint {
    pub position: Vec2,
    /// Direction of travel, radians counter-clockwise from +x.
    pub yaw_rad: f64,
    /// Arc length from the route's start, m.
    pub s_m: f64,
    pub lane_id: String,
    pub lane_width_m: f64,
    pub speed_limit_mps: f64,
    pub option: RoadOption,
    pub in_junction: bool,
}

/// A signalised connection on the route: its stop line at arc length `stop_s_m`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteSignal {
    pub signal: SignalRef,
    pub stop_s_m: f64,
    pub from_lane: String,
}

/// The planned route.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EgoRoute {
    /// Normal (non-junction) edges in order: the route given to SUMO.
    pub edges: Vec<String>,
    pub points: Vec<RoutePoint>,
    pub signals: Vec<RouteSignal>,
    pub left_turns: usize,
    pub right_turns: usize,
}

impl EgoRoute {
    pub fn length_m(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.s_m)
    }
}

/// What route to plan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RouteRequest {
    pub length_m: f64,
    pub seed: u64,
    /// The routes use only lanes (and so connections) that allow this class.
    pub vclass: VehicleClass,
}

/// The SUMO vehicle class of the ego (SUMO's `vClass`): its routes use only lanes that allow
/// it, and SUMO is told the ego is one, so the lane permissions of a real network (bus lanes,
/// no lorries in a residential street, vans allowed into a pedestrian zone) hold for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehicleClass {
    /// Cars, SUVs, pick-ups.
    #[default]
    Passenger,
    /// Vans and light commercial vehicles (SUMO's `delivery`).
    Delivery,
    /// Lorries and heavy vehicles over 3.5 t (SUMO's `truck`).
    Truck,
}

/// Above this mass a vehicle is a truck (the 3.5 t line of the EU's and most licences'
/// car and lorry classes), kg.
pub const TRUCK_MASS_KG: f64 = 3500.0;
/// Below the truck mass, a body at least this tall is a van, m (CARLA's Sprinter 2.56 m and
/// ambulance 2.43 m; its tallest cars, SUVs and pick-ups, are at most 2.10 m).
pub const VAN_HEIGHT_M: f64 = 2.3;

impl VehicleClass {
    /// The class of a vehicle by its mass and body height.
    pub fn of_vehicle(mass_kg: f64, height_m: f64) -> VehicleClass {
        if mass_kg > TRUCK_MASS_KG {
            VehicleClass::Truck
        } else if height_m >= VAN_HEIGHT_M {
            VehicleClass::Delivery
        } else {
            VehicleClass::Passenger
        }
    }

    /// SUMO's name of the class.
    pub fn sumo_name(self) -> &'static str {
        match self {
            VehicleClass::Passenger => "passenger",
            VehicleClass::Delivery => "delivery",
            VehicleClass::Truck => "truck",
        }
    }
}

/// Attempts of the random walk before giving up on turns in both directions.
const ATTEMPTS: usize = 64;

/// One step of the walk: from a lane of the current edge through a connection.
#[derive(Debug, Clone)]
struct Step<'a> {
    from_lane: &'a Lane,
    link: &'a LaneLink,
}

fn is_turn(t: Turn) -> bool {
    matches!(
        t,
        Turn::Left | Turn::Right | Turn::PartialLeft | Turn::PartialRight
    )
}

/// Plans a route of `length_m`; with enough length it contains left and right turns.
pub fn plan_route(map: &RoadMap, request: RouteRequest) -> Result<EgoRoute> {
    let walker = Walker::new(map, request.vclass.sumo_name());
    if walker.start_edges.is_empty() {
        return Err(RouteError::NoRoute(format!(
            "the network has no through-edges that vehicle class {} may drive",
            request.vclass.sumo_name()
        )));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(request.seed);
    let mut best: Option<(Vec<Step<'_>>, &Lane)> = None;
    for _ in 0..ATTEMPTS {
        let Some((steps, start)) = walker.walk(&mut rng, request.length_m) else {
            continue;
        };
        let left = steps
            .iter()
            .any(|s| matches!(s.link.turn, Turn::Left | Turn::PartialLeft));
        let right = steps
            .iter()
            .any(|s| matches!(s.link.turn, Turn::Right | Turn::PartialRight));
        let done = left && right;
        best = Some((steps, start));
        if done {
            break;
        }
    }
    let (steps, start) = best.ok_or_else(|| {
        RouteError::NoRoute(format!(
            "no walk of {} m over lanes for vehicle class {} found in {ATTEMPTS} attempts \
             (every one ran into a dead end first)",
            request.length_m,
            request.vclass.sumo_name()
        ))
    })?;
    let steps = walker.fewer_lane_changes(steps);
    build(map, start, &steps, request.length_m)
}

/// A connection whose signal stays red longer than this at a time is not a route: a game
/// scenario's net (SUMO's bs3d) has programs with 1000 s phases, and an ego at such a light
/// waited out its route's time, s.
pub const ROUTE_LONGEST_RED_S: f64 = 120.0;

struct Walker<'a> {
    map: &'a RoadMap,
    vclass: &'static str,
    start_edges: Vec<&'a str>,
}

impl<'a> Walker<'a> {
    fn new(map: &'a RoadMap, vclass: &'static str) -> Self {
        // Each edge once, in the map's (id) order.
        let mut seen = std::collections::BTreeSet::new();
        let start_edges: Vec<&str> = map
            .lanes
            .iter()
            .filter(|l| !l.internal && l.allows(vclass))
            .map(|l| l.edge_id.as_str())
            .filter(|edge| seen.insert(*edge))
            .filter(|edge| !Self::dead_end(map, edge, vclass))
            .collect();
        Walker {
            map,
            vclass,
            start_edges,
        }
    }

    /// An edge whose every connection the ego may take turns around (or that has none).
    fn dead_end(map: &RoadMap, edge: &str, vclass: &str) -> bool {
        map.edge_lanes_for(edge, vclass).iter().all(|l| {
            l.links.iter().all(|k| {
                k.turn == Turn::TurnAround
                    || !map.lane(&k.to_lane).is_some_and(|to| to.allows(vclass))
            })
        })
    }

    fn walk(&self, rng: &mut ChaCha8Rng, length_m: f64) -> Option<(Vec<Step<'a>>, &'a Lane)> {
        let edge = self.start_edges[rng.random_range(0..self.start_edges.len())];
        let lanes = self.map.edge_lanes_for(edge, self.vclass);
        let start = lanes[rng.random_range(0..lanes.len())];
        let mut steps: Vec<Step<'a>> = Vec::new();
        let mut current_edge = edge;
        let mut previous_from = "";
        let mut travelled = start.length_m;
        while travelled < length_m {
            let candidates = self.candidates(current_edge, previous_from);
            if candidates.is_empty() {
                return None;
            }
            let weights: Vec<f64> = candidates
                .iter()
                .map(|s| if is_turn(s.link.turn) { 2.0 } else { 1.0 })
                .collect();
            let total: f64 = weights.iter().sum();
            let mut pick = rng.random_range(0.0..total);
            let mut chosen = candidates.len() - 1;
            for (i, w) in weights.iter().enumerate() {
                if pick < *w {
                    chosen = i;
                    break;
                }
                pick -= w;
            }
            let step = candidates[chosen].clone();
            let to = self.map.lane(&step.link.to_lane)?;
            travelled += self.via_length(step.link) + to.length_m;
            previous_from = current_edge;
            current_edge = &to.edge_id;
            steps.push(step);
        }
        Some((steps, start))
    }

    /// Connections out of any lane of `edge` that neither turn around, nor go back to the
    /// edge we came from, nor lead into a dead end.
    fn candidates(&self, edge: &'a str, came_from: &str) -> Vec<Step<'a>> {
        let mut out = Vec::new();
        for lane in self.map.edge_lanes_for(edge, self.vclass) {
            for link in &lane.links {
                if link.turn == Turn::TurnAround || link.longest_red_s > ROUTE_LONGEST_RED_S {
                    continue;
                }
                let Some(to) = self
                    .map
                    .lane(&link.to_lane)
                    .filter(|l| l.allows(self.vclass))
                else {
                    continue;
                };
                if to.internal
                    || to.edge_id == came_from
                    || Self::dead_end(self.map, &to.edge_id, self.vclass)
                {
                    continue;
                }
                out.push(Step {
                    from_lane: lane,
                    link,
                });
            }
        }
        out
    }

    /// The same walk (the same edges and turns) through the connections that need the fewest
    /// lane changes, chosen from the last step back: each step takes, among the connections
    /// from its edge into the next, one that ends in the lane the next step leaves from (or
    /// the nearest to it), so a lane change the next turn needs happens on the longer way
    /// before the junction rather than on a short edge just before the next stop line (SUMO's
    /// Ingolstadt: a 27 m edge between two junctions, where a change into a standing queue
    /// waited for good). Ties keep the walk's own choice, then the nearest lane to it.
    fn fewer_lane_changes(&self, mut steps: Vec<Step<'a>>) -> Vec<Step<'a>> {
        for k in (0..steps.len().saturating_sub(1)).rev() {
            let target = steps[k + 1].from_lane;
            let current = steps[k].clone();
            let cost = |s: &Step<'a>| {
                let to = self.map.lane(&s.link.to_lane);
                let change = to.map_or(usize::MAX, |to| to.index.abs_diff(target.index));
                let same = usize::from(!std::ptr::eq(s.link, current.link));
                let moved = s.from_lane.index.abs_diff(current.from_lane.index);
                (change, same, moved)
            };
            // (The edge we came from is no matter: every candidate here leads to the next.)
            let best = self
                .candidates(&current.from_lane.edge_id, "")
                .into_iter()
                .filter(|s| {
                    self.map
                        .lane(&s.link.to_lane)
                        .is_some_and(|to| to.edge_id == target.edge_id)
                })
                .min_by_key(|s| cost(s));
            if let Some(best) = best {
                steps[k] = best;
            }
        }
        steps
    }

    fn via_length(&self, link: &LaneLink) -> f64 {
        internal_chain(self.map, link)
            .iter()
            .map(|l| l.length_m)
            .sum()
    }
}

/// The internal lanes a connection runs through, in order.
fn internal_chain<'a>(map: &'a RoadMap, link: &LaneLink) -> Vec<&'a Lane> {
    let mut chain = Vec::new();
    let mut next = link.via_lane.as_str();
    while let Some(lane) = map.lane(next).filter(|l| l.internal) {
        chain.push(lane);
        if chain.len() > 8 {
            break;
        }
        next = match lane.links.first() {
            Some(l) if !l.via_lane.is_empty() => l.via_lane.as_str(),
            Some(l) => l.to_lane.as_str(),
            None => break,
        };
    }
    chain
}

/// A piece of centre-line with the attributes of its points.
struct Piece<'a> {
    points: Vec<Vec2>,
    lane: &'a Lane,
    /// Second lane of a lane change: points switch to it half-way.
    change_to: Option<&'a Lane>,
    option: RoadOption,
    in_junction: bool,
}

/// Where along its edge a lane change's path starts to leave the entry lane (a share of the
/// edge's length).
pub const LANE_CHANGE_BLEND_START: f64 = 0.3;
/// The share of the edge's length over which a lane change's path blends into the exit lane.
pub const LANE_CHANGE_BLEND_SHARE: f64 = 0.4;

/// A lane-change path along one edge: the entry lane's centre-line blending into the exit
/// lane's over the middle 40 % of the edge (smoothstep), both lanes resampled by arc length.
fn blend(entry: &Lane, exit: &Lane) -> Vec<Vec2> {
    let n = ((entry.length_m / 0.5).ceil() as usize).max(8);
    let a = resample_n(&entry.shape, n);
    let b = resample_n(&exit.shape, n);
    (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            let u = ((t - LANE_CHANGE_BLEND_START) / LANE_CHANGE_BLEND_SHARE).clamp(0.0, 1.0);
            a[k].lerp(b[k], u * u * (3.0 - 2.0 * u))
        })
        .collect()
}

fn build(map: &RoadMap, start: &Lane, steps: &[Step<'_>], length_m: f64) -> Result<EgoRoute> {
    let mut pieces: Vec<Piece<'_>> = Vec::new();
    let mut edges = vec![start.edge_id.clone()];
    let mut entry = start;
    let mut pending_signals: Vec<(usize, SignalRef, String)> = Vec::new();
    for step in steps {
        let exit = step.from_lane;
        if exit.id == entry.id {
            pieces.push(Piece {
                points: entry.shape.clone(),
                lane: entry,
                change_to: None,
                option: RoadOption::LaneFollow,
                in_junction: false,
            });
        } else {
            pieces.push(Piece {
                points: blend(entry, exit),
                lane: entry,
                change_to: Some(exit),
                option: if exit.index > entry.index {
                    RoadOption::ChangeLaneLeft
                } else {
                    RoadOption::ChangeLaneRight
                },
                in_junction: false,
            });
        }
        if let Some(signal) = &step.link.signal {
            pending_signals.push((pieces.len(), signal.clone(), exit.id.clone()));
        }
        let option = match step.link.turn {
            Turn::Left | Turn::PartialLeft => RoadOption::Left,
            Turn::Right | Turn::PartialRight => RoadOption::Right,
            _ => RoadOption::Straight,
        };
        for lane in internal_chain(map, step.link) {
            pieces.push(Piece {
                points: lane.shape.clone(),
                lane,
                change_to: None,
                option,
                in_junction: true,
            });
        }
        let to = map
            .lane(&step.link.to_lane)
            .ok_or_else(|| RouteError::NoRoute(format!("unknown lane {}", step.link.to_lane)))?;
        edges.push(to.edge_id.clone());
        entry = to;
    }
    pieces.push(Piece {
        points: entry.shape.clone(),
        lane: entry,
        change_to: None,
        option: RoadOption::LaneFollow,
        in_junction: false,
    });

    // Concatenate into one polyline; remember where each piece starts (stop lines sit at the
    // start of the piece after the approach lane).
    let mut raw: Vec<Vec2> = Vec::new();
    let mut owner: Vec<usize> = Vec::new();
    let mut piece_start_vertex = Vec::with_capacity(pieces.len());
    for (i, piece) in pieces.iter().enumerate() {
        piece_start_vertex.push(raw.len().saturating_sub(1));
        for p in &piece.points {
            if raw.last().is_some_and(|q: &Vec2| q.distance(*p) < 0.01) {
                continue;
            }
            raw.push(*p);
            owner.push(i);
        }
    }
    let cumulative = arc_lengths(&raw);
    let total = cumulative.last().copied().unwrap_or(0.0).min(length_m);
    let count = (total / ROUTE_SPACING_M).floor() as usize + 1;
    let mut points = Vec::with_capacity(count);
    for k in 0..count {
        let s = k as f64 * ROUTE_SPACING_M;
        let (position, segment) = point_at(&raw, &cumulative, s);
        let piece = &pieces[owner[segment + 1]];
        let a = raw[segment];
        let b = raw[(segment + 1).min(raw.len() - 1)];
        // The lane of a lane change is the nearer of the two.
        let lane = match piece.change_to {
            Some(to)
                if crate::geometry::distance_to_polyline(&to.shape, position)
                    < crate::geometry::distance_to_polyline(&piece.lane.shape, position) =>
            {
                to
            }
            _ => piece.lane,
        };
        points.push(RoutePoint {
            position,
            yaw_rad: wrap_angle((b - a).heading()),
            s_m: s,
            lane_id: lane.id.clone(),
            lane_width_m: lane.width_m,
            speed_limit_mps: lane.speed_limit_mps,
            option: piece.option,
            in_junction: piece.in_junction,
        });
    }
    let signals = pending_signals
        .into_iter()
        .map(|(piece, signal, from_lane)| RouteSignal {
            signal,
            stop_s_m: cumulative[piece_start_vertex[piece].min(cumulative.len() - 1)],
            from_lane,
        })
        .filter(|s| s.stop_s_m <= total)
        .collect();
    // Edges beyond the cut are dropped from the SUMO route too: keep one edge per run of
    // normal-lane points (a lane change stays on its edge).
    let edge_of = |p: &RoutePoint| {
        map.lane(&p.lane_id)
            .filter(|l| !l.internal)
            .map(|l| l.edge_id.as_str())
    };
    let mut driven: Vec<&str> = Vec::new();
    let mut previous_in_junction = true;
    for p in &points {
        if let Some(edge) = edge_of(p)
            && (previous_in_junction || driven.last() != Some(&edge))
        {
            driven.push(edge);
        }
        previous_in_junction = p.in_junction;
    }
    edges.truncate(driven.len());
    // Turns actually driven within the cut: runs of junction points by their option.
    let count_turns = |option| {
        points
            .windows(2)
            .filter(|w| w[1].option == option && w[0].option != option)
            .count()
    };
    let (left_turns, right_turns) = (
        count_turns(RoadOption::Left),
        count_turns(RoadOption::Right),
    );
    Ok(EgoRoute {
        edges,
        points,
        signals,
        left_turns,
        right_turns,
    })
}
