//! Street furniture: trees, street-light poles, bins and bus stops along the sidewalks, placed
//! once per episode from the road map and the seed (deterministic), each in CARLA 0.9.12's
//! semantic class: vegetation, pole, static, and a bus stop's shelter (static) with its sign
//! (traffic sign). They stand in the sidewalk's kerb-side band, clear of junctions, where the
//! ground is sidewalk; the sensors see them, the traffic does not (nothing drives there).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::Pose2;
use crate::geometry::{Vec2, arc_lengths, offset_polyline, point_at};
use crate::road_map::{Lane, LaneKind, RoadMap};

use super::primitives::{GroundMap, Prism, Surface};
use mvdata_schemas::carla::class;

/// Props keep this far from either end of their lane (the junctions and crossings), m.
const END_CLEARANCE_M: f64 = 10.0;
/// The gap from one prop to the next along a kerb, m.
const GAP_M: (f64, f64) = (7.0, 16.0);
/// How far outside the kerb a prop's centre stands, m.
const KERB_OFFSET_M: f64 = 0.7;

/// What stands at one place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Tree,
    Pole,
    Bin,
    BusStop,
}

/// The prisms of the props along every road edge's kerb: outside its rightmost carriageway or
/// parking lane.
pub fn place(map: &RoadMap, ground: &GroundMap, seed: u64) -> Vec<Prism> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7072_6f70_7300_0003);
    let mut kerbs: Vec<&Lane> = map
        .lanes
        .iter()
        .filter(|l| !l.internal && (l.kind().is_carriageway() || l.kind() == LaneKind::Parking))
        .collect();
    kerbs.sort_by_key(|l| (l.edge_id.as_str(), l.index));
    kerbs.dedup_by_key(|l| l.edge_id.as_str());
    let mut out = Vec::new();
    for lane in kerbs {
        let line = offset_polyline(&lane.shape, -(lane.width_m / 2.0 + KERB_OFFSET_M));
        let s = arc_lengths(&line);
        let length = *s.last().unwrap_or(&0.0);
        let mut at = END_CLEARANCE_M + rng.random_range(0.0..GAP_M.0);
        let mut bus_stop_done = false;
        while at < length - END_CLEARANCE_M {
            let (position, i) = point_at(&line, &s, at);
            let yaw_rad = (line[i + 1] - line[i]).heading();
            let pose = Pose2 { position, yaw_rad };
            let roll: f64 = rng.random_range(0.0..1.0);
            let kind = if !bus_stop_done && roll < 0.06 {
                bus_stop_done = true;
                Kind::BusStop
            } else if roll < 0.5 {
                Kind::Tree
            } else if roll < 0.8 {
                Kind::Pole
            } else {
                Kind::Bin
            };
            let prisms = shape(kind, pose, &mut rng);
            if prisms.iter().all(|p| on_sidewalk(ground, p)) {
                out.extend(prisms);
            }
            at += rng.random_range(GAP_M.0..GAP_M.1);
        }
    }
    out
}

/// Whether a prism's footprint (its corners and centre) lies on sidewalk or plain ground: a
/// prop never stands on a road, a marking or a track.
fn on_sidewalk(ground: &GroundMap, p: &Prism) -> bool {
    let forward = Vec2::from_heading(p.pose.yaw_rad);
    let left = Vec2::new(-forward.y, forward.x);
    let c = p.pose.position;
    let (l, w) = (p.half_length_m, p.half_width_m);
    [(0.0, 0.0), (l, w), (l, -w), (-l, w), (-l, -w)]
        .into_iter()
        .all(|(a, b)| {
            matches!(
                ground.surface(c + forward * a + left * b),
                Surface::Sidewalk | Surface::Ground
            )
        })
}

/// A prop's prisms at `pose` (along the kerb).
fn shape(kind: Kind, pose: Pose2, rng: &mut ChaCha8Rng) -> Vec<Prism> {
    // The pose moved `along_m` along the kerb and `outward_m` away from the road.
    let at = |along_m: f64, outward_m: f64| Pose2 {
        position: pose.position
            + Vec2::from_heading(pose.yaw_rad) * along_m
            + Vec2::from_heading(pose.yaw_rad - std::f64::consts::FRAC_PI_2) * outward_m,
        yaw_rad: pose.yaw_rad,
    };
    let grey = [120, 120, 125];
    match kind {
        Kind::Tree => {
            let trunk_m = rng.random_range(2.2..3.0);
            let crown_m = rng.random_range(1.2..1.6);
            let top_m = trunk_m + rng.random_range(2.0..3.5);
            let green = [
                rng.random_range(40..80),
                rng.random_range(95..140),
                rng.random_range(35..60),
            ];
            vec![
                Prism::new(
                    pose,
                    0.3,
                    0.3,
                    (0.0, trunk_m),
                    class::VEGETATION,
                    [95, 70, 45],
                ),
                // The crown stands out from the trunk, away from the road.
                Prism::new(
                    at(0.0, crown_m / 2.0 - 0.2),
                    2.0 * crown_m,
                    crown_m,
                    (trunk_m - 0.4, top_m),
                    class::VEGETATION,
                    green,
                ),
            ]
        }
        Kind::Pole => {
            let height_m = rng.random_range(5.0..7.0);
            vec![Prism::new(
                pose,
                0.2,
                0.2,
                (0.0, height_m),
                class::POLE,
                grey,
            )]
        }
        Kind::Bin => vec![Prism::new(
            pose,
            0.6,
            0.6,
            (0.0, 1.0),
            class::STATIC,
            [50, 90, 60],
        )],
        // The shelter's back wall and roof, and the stop's sign on its pole.
        Kind::BusStop => vec![
            Prism::new(
                at(0.0, 1.1),
                3.5,
                0.12,
                (0.0, 2.4),
                class::STATIC,
                [150, 165, 175],
            ),
            Prism::new(
                at(0.0, 0.6),
                3.6,
                1.1,
                (2.4, 2.6),
                class::STATIC,
                [70, 80, 90],
            ),
            Prism::new(at(2.2, -0.1), 0.1, 0.1, (0.0, 2.2), class::POLE, grey),
            Prism::new(
                at(2.2, -0.1),
                0.06,
                0.5,
                (2.2, 2.7),
                class::TRAFFIC_SIGN,
                [240, 200, 30],
            ),
        ],
    }
}
