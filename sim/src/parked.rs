//! Parked cars: catalogue cars and vans standing along the parking lanes of a town (our
//! generated towns have one beside the kerb of every street: a lane only SUMO's `custom1`
//! class may use, so no road user drives there), placed once per episode from the road map and
//! the seed. They are road users that never move: every sensor sees them, the expert's
//! forecast and the infraction monitor know them (a collision with one is a collision with a
//! static object), and SUMO does not need them (no one drives in their lane).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::{Vec2, arc_lengths, point_at};
use crate::pose::Pose2;
use crate::road_map::{LaneKind, RoadMap};
use crate::scene::{ActorKind, NearbyActor};

/// Prefix of parked cars' ids (`infractions` counts a collision with one as static).
pub const PARKED_PREFIX: &str = "parked.kerb.";
/// Cars keep this far from either end of their lane (the junction and its crossing), m.
const END_CLEARANCE_M: f64 = 7.0;
/// The gap between a car and the next, m, and the share of places taken.
const GAP_M: (f64, f64) = (0.8, 3.0);
const OCCUPANCY: f64 = 0.6;
/// A parked car stands this far from the kerb and leaves at least this much of its lane free
/// on the side of the traffic, m (a forecast of a vehicle turning into the lane beside must
/// not find it in its way).
const KERB_GAP_M: f64 = 0.15;
const MIN_CLEARANCE_M: f64 = 0.35;
/// Vehicles no taller than this park here (no trucks), m.
const MAX_HEIGHT_M: f64 = 2.1;

/// The parked cars of a map, in lane order (ids `parked.<n>`).
pub fn place(map: &RoadMap, seed: u64) -> Vec<NearbyActor> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7061_726b_6564_0004);
    let models: Vec<_> = mvdata_schemas::catalogue()
        .iter()
        .filter(|p| p.extent.height_m <= MAX_HEIGHT_M && p.extent.length_m <= 5.5)
        .collect();
    let mut out = Vec::new();
    for lane in map
        .lanes
        .iter()
        .filter(|l| !l.internal && l.kind() == LaneKind::Parking)
    {
        let s = arc_lengths(&lane.shape);
        let length = *s.last().unwrap_or(&0.0);
        let mut at = END_CLEARANCE_M + rng.random_range(0.0..GAP_M.1);
        loop {
            let model = models[rng.random_range(0..models.len())];
            let e = &model.extent;
            let end = at + e.length_m;
            if end > length - END_CLEARANCE_M {
                break;
            }
            if rng.random_range(0.0..1.0) < OCCUPANCY {
                let centre_s = at + e.length_m / 2.0;
                let (on_lane, i) = point_at(&lane.shape, &s, centre_s);
                let yaw_rad = (lane.shape[i + 1] - lane.shape[i]).heading();
                // Its body (the catalogue's width counts the mirrors) against the kerb.
                let width_m = e.width_m.min(lane.width_m - MIN_CLEARANCE_M - KERB_GAP_M);
                let to_kerb = (lane.width_m - width_m) / 2.0 - KERB_GAP_M;
                let position =
                    on_lane + Vec2::from_heading(yaw_rad - std::f64::consts::FRAC_PI_2) * to_kerb;
                out.push(NearbyActor {
                    kind: ActorKind::Vehicle,
                    id: format!("{PARKED_PREFIX}{}", out.len()),
                    type_id: model.id.clone(),
                    lane_id: lane.id.clone(),
                    pose: Pose2 { position, yaw_rad },
                    speed_mps: 0.0,
                    accel_mps2: 0.0,
                    length_m: e.length_m,
                    width_m,
                    height_m: e.height_m,
                    braking: false,
                    blinker_left: false,
                    blinker_right: false,
                });
            }
            at = end + rng.random_range(GAP_M.0..GAP_M.1);
        }
    }
    out
}
