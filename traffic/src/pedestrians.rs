//! Pedestrians: seeded SUMO persons that walk the network's sidewalks, walking areas and
//! crossings (never along a road without a sidewalk) (SUMO's own pedestrian model: they keep to walkable lanes, wait at signalised
//! crossings and take the right of way at unsignalised ones), replaced when they arrive so the
//! count holds. A network without sidewalks has none.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::Result;
use crate::sumo::Sumo;
use crate::walks::WalkNetwork;
use mvdata_sim::geometry::{Vec2, distance_to_polyline};
use mvdata_sim::road_map::{LaneKind, RoadMap};

/// Prefix of pedestrian ids.
pub const PEDESTRIAN_PREFIX: &str = "ped.";
/// SUMO's default pedestrian type (0.215 m x 0.478 m x 1.72 m, 1.39 m/s with a spread).
const PEDESTRIAN_TYPE: &str = "DEFAULT_PEDTYPE";
/// Destinations tried per upkeep before giving up until the next.
const ROUTE_TRIES: usize = 20;
/// Replacements start on sidewalks no nearer the ego than this, m (a person does not appear
/// out of nothing in front of its sensors); the first fill may start anywhere.
pub const SPAWN_CLEAR_OF_EGO_M: f64 = 40.0;
/// Sidewalks shorter than this are no origin or destination, m.
const MIN_SIDEWALK_M: f64 = 10.0;

/// One sidewalk edge a walk may start or end on.
#[derive(Debug)]
struct Sidewalk {
    edge_id: String,
    length_m: f64,
    shape: Vec<Vec2>,
}

/// The pedestrians of an episode.
#[derive(Debug)]
pub struct Pedestrians {
    target: usize,
    rng: ChaCha8Rng,
    next_id: u64,
    alive: usize,
    sidewalks: Vec<Sidewalk>,
    /// How the sidewalks join (a walk SUMO cannot walk would stop the simulation).
    network: WalkNetwork,
}

impl Pedestrians {
    /// Prepares `target` pedestrians on the map's sidewalks (none where it has none).
    pub fn new(map: &RoadMap, target: usize, seed: u64) -> Pedestrians {
        let sidewalks = map
            .lanes
            .iter()
            .filter(|l| !l.internal && l.kind() == LaneKind::Sidewalk)
            .filter(|l| l.length_m >= MIN_SIDEWALK_M)
            .map(|l| Sidewalk {
                edge_id: l.edge_id.clone(),
                length_m: l.length_m,
                shape: l.shape.clone(),
            })
            .collect();
        Pedestrians {
            target,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x7065_6465_7374_7269),
            next_id: 0,
            alive: 0,
            sidewalks,
            network: WalkNetwork::new(map),
        }
    }

    /// Counts the walking pedestrians and adds walks up to the target. The first fill starts
    /// them anywhere; later ones at least [`SPAWN_CLEAR_OF_EGO_M`] from the ego at `ego`.
    pub fn maintain(&mut self, sumo: &mut Sumo, ego: Vec2) -> Result<()> {
        self.alive = sumo
            .person_ids()?
            .iter()
            .filter(|id| id.starts_with(PEDESTRIAN_PREFIX))
            .count();
        let clear_m = if self.next_id == 0 {
            0.0
        } else {
            SPAWN_CLEAR_OF_EGO_M
        };
        let mut failures = 0;
        while self.alive < self.target && failures < ROUTE_TRIES && self.sidewalks.len() > 1 {
            if self.spawn(sumo, ego, clear_m)? {
                self.alive += 1;
            } else {
                failures += 1;
            }
        }
        Ok(())
    }

    fn spawn(&mut self, sumo: &mut Sumo, ego: Vec2, clear_m: f64) -> Result<bool> {
        let n = self.sidewalks.len();
        let (from, to) = (self.rng.random_range(0..n), self.rng.random_range(0..n));
        let depart_share: f64 = self.rng.random_range(0.05..0.95);
        let arrival_share: f64 = self.rng.random_range(0.05..0.95);
        let (origin, destination) = (&self.sidewalks[from], &self.sidewalks[to]);
        if from == to || distance_to_polyline(&origin.shape, ego) < clear_m {
            return Ok(false);
        }
        // Only a walk on sidewalks that SUMO's pedestrian model can walk (crate::walks).
        let edges = sumo.find_walk(&origin.edge_id, &destination.edge_id)?;
        if !self.network.can_walk(&edges) {
            return Ok(false);
        }
        let id = format!("{PEDESTRIAN_PREFIX}{}", self.next_id);
        self.next_id += 1;
        sumo.add_walking_person(
            &id,
            PEDESTRIAN_TYPE,
            &edges,
            depart_share * origin.length_m,
            arrival_share * destination.length_m,
        )?;
        Ok(true)
    }
}
