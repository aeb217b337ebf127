//! What the sensors see: a ground map (road, bike lanes, lane markings, sidewalks, tracks, plain
//! ground) rasterised once per episode from the road map and its lane kinds, buildings placed
//! deterministically off the road from the net and the seed, traffic-light poles with lamps, and
//! each frame's vehicles as prisms.

use std::collections::{BTreeMap, BTreeSet};

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::Pose2;
use crate::geometry::{Vec2, arc_lengths, offset_polyline, wrap_angle};
use crate::road_map::{Lane, LaneKind, MarkingColor, MarkingKind, RoadMap, SignalRef};
use crate::scene::{LightState, NearbyActor};

use super::look::Look;
use super::primitives::{GroundMap, Prism, Surface};
use super::shapes;

use mvdata_schemas::carla::class;

/// Width of the sidewalk drawn along the outer edge of a road whose net has none, m.
pub const SIDEWALK_WIDTH_M: f64 = 2.5;
/// Painted line width, m, and the dash pattern of dashed lines.
const LINE_WIDTH_M: f64 = 0.15;
const DASH_ON_M: f64 = 3.0;
const DASH_OFF_M: f64 = 6.0;
/// A signalised lane's stop line: a bar this deep across the lane's end, m.
const STOP_BAR_M: f64 = 0.3;
/// A crossing's zebra stripes along its walk, m.
const ZEBRA_ON_M: f64 = 0.5;
const ZEBRA_OFF_M: f64 = 0.5;
/// Buildings keep this far from road and sidewalk, m.
const BUILDING_SETBACK_M: f64 = 2.0;

/// A traffic-light pole with its lamp, standing beside a stop line.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalPost {
    pub tls_id: String,
    pub link_index: usize,
    pub position: Vec2,
    /// Where the lamp's lit face looks: toward the traffic that comes to its stop line
    /// (radians counter-clockwise from +x). Its other faces are the dark housing.
    pub facing_yaw_rad: f64,
}

/// A signalised lane's stop line: its ends across the lane (left and right seen in the
/// direction of travel) and the signal links that leave it.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalStopLine {
    pub lane_id: String,
    pub edge_id: String,
    pub lane_width_m: f64,
    pub left: Vec2,
    pub right: Vec2,
    pub signals: Vec<SignalRef>,
}

impl SignalStopLine {
    pub fn centre(&self) -> Vec2 {
        self.left.lerp(self.right, 0.5)
    }

    /// The direction of travel over the line.
    pub fn heading_rad(&self) -> f64 {
        let across = self.right - self.left;
        // Left to right turned 90 degrees counter-clockwise is forward.
        Vec2::new(-across.y, across.x).heading()
    }
}

/// The static part of the scene, built once per episode.
#[derive(Debug, Clone)]
pub struct StaticWorld {
    /// The episode's sun, sky and palettes.
    pub look: Look,
    pub ground: GroundMap,
    pub buildings: Vec<Prism>,
    /// Trees, poles, bins and bus stops along the sidewalks (`props`).
    pub props: Vec<Prism>,
    pub posts: Vec<SignalPost>,
    pub stop_lines: Vec<SignalStopLine>,
}

/// Road users farther from the sensors than this are drawn as plain boxes, m.
pub const SHAPE_DETAIL_M: f64 = 50.0;
/// Props farther than this are not drawn, m (a tree there is 3 pixels wide).
pub const PROP_DRAW_DISTANCE_M: f64 = 150.0;

const POLE_HEIGHT_M: f64 = 3.5;
const LAMP_HEIGHT_M: f64 = 1.0;
/// The lamp's housing (square, on the pole) and the lit lens set into its face toward the
/// approach, m: the lens stands out of the housing by 1 cm, so only that face shows the colour.
const LAMP_SIDE_M: f64 = 0.4;
const LENS_WIDTH_M: f64 = 0.3;
const LENS_DEPTH_M: f64 = 0.05;
const LENS_PROUD_M: f64 = 0.01;
const LENS_MARGIN_M: f64 = 0.1;
const HOUSING_COLOR: [u8; 3] = [35, 35, 35];

impl StaticWorld {
    /// A world of plain ground with nothing on it (for tests and calibration scenes).
    pub fn empty() -> StaticWorld {
        StaticWorld {
            look: Look::default(),
            ground: GroundMap::new(Vec2::new(0.0, 0.0), Vec2::new(1.0, 1.0)),
            buildings: Vec::new(),
            props: Vec::new(),
            posts: Vec::new(),
            stop_lines: Vec::new(),
        }
    }

    /// Rasterises the road map and places buildings (seeded) and signal posts, in the look
    /// drawn from the seed.
    pub fn build(map: &RoadMap, seed: u64) -> StaticWorld {
        let look = Look::draw(seed);
        let margin = 40.0;
        let min = map.boundary_min - Vec2::new(margin, margin);
        let max = map.boundary_max + Vec2::new(margin, margin);
        let mut ground = GroundMap::new(min, max);
        // Carriageways: every road, bus and bike lane's full width (junction paths too), then
        // the junction areas.
        let band = |ground: &mut GroundMap, lane: &Lane, s: Surface, only_over| {
            ground.fill_band(
                &lane.shape,
                lane.width_m / 2.0,
                -lane.width_m / 2.0,
                s,
                only_over,
            );
        };
        for lane in &map.lanes {
            match lane.kind() {
                LaneKind::Road | LaneKind::Bus | LaneKind::Parking => {
                    band(&mut ground, lane, Surface::Road, None)
                }
                LaneKind::Bike => band(&mut ground, lane, Surface::BikeLane, None),
                LaneKind::Rail | LaneKind::Sidewalk | LaneKind::Closed => {}
            }
        }
        for junction in &map.junctions {
            fill_polygon_fan(&mut ground, &junction.shape);
        }
        // The net's own sidewalks and walking areas (crossings stay road), and its tracks where
        // they are not embedded in a road.
        for lane in &map.lanes {
            match lane.kind() {
                LaneKind::Sidewalk if !lane.is_crossing() => {
                    band(&mut ground, lane, Surface::Sidewalk, None)
                }
                LaneKind::Rail if !lane.internal => {
                    band(&mut ground, lane, Surface::Rail, Some(Surface::Ground))
                }
                _ => {}
            }
        }
        // A net without sidewalks (a generated town) gets one along the outer edge of every
        // road edge's rightmost carriageway lane.
        let has_sidewalk: BTreeSet<&str> = map
            .lanes
            .iter()
            .filter(|l| !l.internal && l.kind() == LaneKind::Sidewalk)
            .map(|l| l.edge_id.as_str())
            .collect();
        let mut rightmost: Vec<&Lane> = map
            .lanes
            .iter()
            .filter(|l| !l.internal && (l.kind().is_carriageway() || l.kind() == LaneKind::Parking))
            .filter(|l| !has_sidewalk.contains(l.edge_id.as_str()))
            .collect();
        rightmost.sort_by_key(|l| (l.edge_id.as_str(), l.index));
        rightmost.dedup_by_key(|l| l.edge_id.as_str());
        for lane in rightmost {
            let edge = offset_polyline(&lane.shape, -lane.width_m / 2.0);
            ground.fill_band(
                &edge,
                0.0,
                -SIDEWALK_WIDTH_M,
                Surface::Sidewalk,
                Some(Surface::Ground),
            );
        }
        // Markings, painted over road.
        for marking in &map.markings {
            let surface = match (marking.color, marking.kind) {
                (MarkingColor::White, MarkingKind::Solid) => Surface::LineWhite,
                (MarkingColor::Yellow, MarkingKind::Solid) => Surface::LineYellow,
                (MarkingColor::White, MarkingKind::Dashed) => Surface::LineWhiteDashed,
                (MarkingColor::Yellow, MarkingKind::Dashed) => Surface::LineYellowDashed,
            };
            match marking.kind {
                MarkingKind::Solid => ground.fill_band(
                    &marking.points,
                    LINE_WIDTH_M / 2.0,
                    -LINE_WIDTH_M / 2.0,
                    surface,
                    None,
                ),
                MarkingKind::Dashed => {
                    for dash in dashes(&marking.points, DASH_ON_M, DASH_OFF_M) {
                        ground.fill_band(
                            &dash,
                            LINE_WIDTH_M / 2.0,
                            -LINE_WIDTH_M / 2.0,
                            surface,
                            None,
                        );
                    }
                }
            }
        }
        // Stop bars across the ends of signalised lanes, and zebra stripes over crossings.
        for stop in &map.stop_lines {
            ground.fill_band(
                &[stop.left, stop.right],
                0.0,
                -STOP_BAR_M,
                Surface::LineWhite,
                None,
            );
        }
        for lane in map.lanes.iter().filter(|l| l.is_crossing()) {
            for stripe in dashes(&lane.shape, ZEBRA_ON_M, ZEBRA_OFF_M) {
                ground.fill_band(
                    &stripe,
                    lane.width_m / 2.0,
                    -lane.width_m / 2.0,
                    Surface::Crosswalk,
                    Some(Surface::Road),
                );
            }
        }
        let buildings = place_buildings(&ground, min, max, seed, look.building);
        let props = super::props::place(map, &ground, seed);
        let posts = signal_posts(map);
        let stop_lines = map
            .stop_lines
            .iter()
            .filter(|stop| !stop.signals.is_empty())
            .filter_map(|stop| {
                let lane = map.lane(&stop.lane_id)?;
                Some(SignalStopLine {
                    lane_id: stop.lane_id.clone(),
                    edge_id: lane.edge_id.clone(),
                    lane_width_m: lane.width_m,
                    left: stop.left,
                    right: stop.right,
                    signals: stop.signals.clone(),
                })
            })
            .collect();
        StaticWorld {
            look,
            ground,
            buildings,
            props,
            posts,
            stop_lines,
        }
    }

    /// The prisms of a frame seen from `viewer`: buildings, the props within
    /// [`PROP_DRAW_DISTANCE_M`], posts with lamps (the colour each shows now, lit on the face
    /// toward its approach only), and the road users in their shapes (`shapes`) within
    /// [`SHAPE_DETAIL_M`], as plain boxes of their extent beyond (a car 50 m away is 14 pixels
    /// wide; its wheels, cabin and lamps a few each).
    pub fn frame_prisms(
        &self,
        actors: &[NearbyActor],
        light: &dyn Fn(&str, usize) -> LightState,
        viewer: Vec2,
    ) -> Vec<Prism> {
        let mut prisms = self.buildings.clone();
        prisms.extend(
            self.props
                .iter()
                .filter(|p| p.pose.position.distance(viewer) <= PROP_DRAW_DISTANCE_M),
        );
        for post in &self.posts {
            let pose = Pose2 {
                position: post.position,
                yaw_rad: 0.0,
            };
            prisms.push(Prism::new(
                pose,
                0.3,
                0.3,
                (0.0, POLE_HEIGHT_M),
                class::POLE,
                [90, 90, 90],
            ));
            let color = match light(&post.tls_id, post.link_index) {
                LightState::Red => [230, 20, 20],
                LightState::Yellow | LightState::RedYellow => [240, 200, 20],
                LightState::Green => [20, 210, 60],
                LightState::Off => [40, 40, 40],
            };
            let housing = Pose2 {
                position: post.position,
                yaw_rad: post.facing_yaw_rad,
            };
            prisms.push(Prism::new(
                housing,
                LAMP_SIDE_M,
                LAMP_SIDE_M,
                (POLE_HEIGHT_M, POLE_HEIGHT_M + LAMP_HEIGHT_M),
                class::TRAFFIC_LIGHT,
                HOUSING_COLOR,
            ));
            let lens = Pose2 {
                position: post.position
                    + Vec2::from_heading(post.facing_yaw_rad)
                        * ((LAMP_SIDE_M - LENS_DEPTH_M) / 2.0 + LENS_PROUD_M),
                yaw_rad: post.facing_yaw_rad,
            };
            prisms.push(Prism::new(
                lens,
                LENS_DEPTH_M,
                LENS_WIDTH_M,
                (
                    POLE_HEIGHT_M + LENS_MARGIN_M,
                    POLE_HEIGHT_M + LAMP_HEIGHT_M - LENS_MARGIN_M,
                ),
                class::TRAFFIC_LIGHT,
                color,
            ));
        }
        for actor in actors {
            if actor.pose.position.distance(viewer) <= SHAPE_DETAIL_M {
                shapes::push_actor(&mut prisms, actor, self.look.vehicle_palette);
            } else {
                shapes::push_actor_box(&mut prisms, actor, self.look.vehicle_palette);
            }
        }
        prisms
    }
}

/// Fills a (possibly non-convex, star-shaped) junction outline as a fan of triangles from its
/// centroid.
fn fill_polygon_fan(ground: &mut GroundMap, shape: &[Vec2]) {
    if shape.len() < 3 {
        return;
    }
    let n = shape.len() as f64;
    let c = shape.iter().fold(Vec2::default(), |acc, p| acc + *p) * (1.0 / n);
    for i in 0..shape.len() {
        let (a, b) = (shape[i], shape[(i + 1) % shape.len()]);
        ground.fill_convex(&[c, a, b], Surface::Road, None);
    }
}

/// The "on" pieces of a dashed line, `on_m` long with `off_m` between.
fn dashes(line: &[Vec2], on_m: f64, off_m: f64) -> Vec<Vec<Vec2>> {
    let s = arc_lengths(line);
    let total = *s.last().unwrap_or(&0.0);
    let mut out = Vec::new();
    let mut start = 0.0;
    while start < total {
        let end = (start + on_m).min(total);
        let at = |d: f64| {
            let i = s
                .partition_point(|&c| c <= d)
                .saturating_sub(1)
                .min(line.len().saturating_sub(2));
            let seg = (s[i + 1] - s[i]).max(1e-9);
            line[i].lerp(line[i + 1], ((d - s[i]) / seg).clamp(0.0, 1.0))
        };
        if line.len() >= 2 {
            out.push(vec![at(start), at(end)]);
        }
        start += on_m + off_m;
    }
    out
}

/// Buildings on a jittered 16 m lattice, kept where the whole footprint plus a setback is plain
/// ground; heights 6-30 m, shades around `base_color`. Deterministic for a road map and seed.
fn place_buildings(
    ground: &GroundMap,
    min: Vec2,
    max: Vec2,
    seed: u64,
    base_color: [u8; 3],
) -> Vec<Prism> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6275_696c_6469_6e67);
    let spacing = 16.0;
    let mut out = Vec::new();
    let mut y = min.y + spacing / 2.0;
    while y < max.y {
        let mut x = min.x + spacing / 2.0;
        while x < max.x {
            let length = rng.random_range(8.0..14.0);
            let width = rng.random_range(8.0..14.0);
            let height = rng.random_range(6.0..30.0);
            let jitter = Vec2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let center = Vec2::new(x, y) + jitter;
            let free = (0..=6).all(|i| {
                (0..=6).all(|j| {
                    let p = center
                        + Vec2::new(
                            (i as f64 / 6.0 - 0.5) * (length + 2.0 * BUILDING_SETBACK_M),
                            (j as f64 / 6.0 - 0.5) * (width + 2.0 * BUILDING_SETBACK_M),
                        );
                    ground.surface(p) == Surface::Ground
                })
            });
            if free {
                let shade: f64 = rng.random_range(0.7..1.15);
                out.push(Prism::new(
                    Pose2 {
                        position: center,
                        yaw_rad: 0.0,
                    },
                    length,
                    width,
                    (0.0, height),
                    class::BUILDING,
                    base_color.map(|c| (c as f64 * shade).min(255.0) as u8),
                ));
            }
            x += spacing;
        }
        y += spacing;
    }
    out
}

/// One post per signalised approach edge, 1 m outside the right end of its rightmost stop line
/// (the lowest lane index with one: a sidewalk, when the edge has one, is index 0).
fn signal_posts(map: &RoadMap) -> Vec<SignalPost> {
    let mut rightmost: BTreeMap<&str, (usize, &crate::road_map::StopLine)> = BTreeMap::new();
    for stop in &map.stop_lines {
        let Some(lane) = map.lane(&stop.lane_id) else {
            continue;
        };
        if stop.signals.is_empty() {
            continue;
        }
        let entry = rightmost
            .entry(lane.edge_id.as_str())
            .or_insert((lane.index, stop));
        if lane.index < entry.0 {
            *entry = (lane.index, stop);
        }
    }
    let mut out: Vec<SignalPost> = Vec::new();
    for (_, stop) in rightmost.into_values() {
        let outward = stop.right - stop.left;
        let outward = outward * (1.0 / outward.norm().max(1e-9));
        // Left to right turned 90 degrees counter-clockwise is the direction of travel; the
        // lamp looks the other way, at the traffic coming.
        let travel = Vec2::new(-outward.y, outward.x);
        out.push(SignalPost {
            tls_id: stop.signals[0].tls_id.clone(),
            link_index: stop.signals[0].link_index,
            position: stop.right + outward * 1.0,
            facing_yaw_rad: wrap_angle(travel.heading() + std::f64::consts::PI),
        });
    }
    out
}
