//! Pedestrians: seeded SUMO persons that walk the network's sidewalks, walking areas and
//! crossings (never along a road without a sidewalk) (SUMO's own pedestrian model: they keep to walkable lanes, wait at signalised
//! crossings and take the right of way at unsignalised ones), replaced when they arrive so the
//! count holds; or, with a radius, only around the ego ([`crate::around`]). A network without
//! sidewalks has none.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::around::{self, Places};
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
    /// The pedestrians live within this radius of the ego (`None`: over the whole town), m.
    radius_m: Option<f64>,
    /// The sidewalks' centre-lines, to start walks around the ego from.
    places: Places,
    /// The ego's position at the last upkeep.
    last_ego: Option<Vec2>,
}

impl Pedestrians {
    /// Prepares `target` pedestrians on the map's sidewalks (none where it has none), or with
    /// `radius_m` the share of them the sidewalks within it of the ego take.
    pub fn new(map: &RoadMap, target: usize, seed: u64, radius_m: Option<f64>) -> Pedestrians {
        let sidewalks: Vec<Sidewalk> = map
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
            // A town-wide crowd starts evenly over the sidewalks (each as likely, wherever
            // along), and in an episode's minutes walks a few hundred metres at most: it is
            // about where it started, so the crowd around the ego is spread the same way.
            places: Places::new(sidewalks.iter().map(|s| s.shape.clone()).collect())
                .weighted(vec![1.0; sidewalks.len()]),
            sidewalks,
            network: WalkNetwork::new(map),
            radius_m,
            last_ego: None,
        }
    }

    /// Counts the walking pedestrians and adds walks up to the target. The first fill starts
    /// them anywhere; later ones at least [`SPAWN_CLEAR_OF_EGO_M`] from the ego at `ego`.
    pub fn maintain(&mut self, sumo: &mut Sumo, ego: Vec2) -> Result<()> {
        if let Some(radius_m) = self.radius_m {
            return self.maintain_around(sumo, ego, radius_m);
        }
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

    /// [`Pedestrians::maintain`] around the ego: removes the pedestrians beyond the radius and
    /// its margin, then adds walks until the radius holds the share of the target its
    /// sidewalks take, starting between [`around::CLEAR_OF_EGO_M`] and the radius (the first
    /// fill anywhere within it).
    fn maintain_around(&mut self, sumo: &mut Sumo, ego: Vec2, radius_m: f64) -> Result<()> {
        let last_ego = self.last_ego.replace(ego);
        let near = sumo
            .persons_near(ego.x, ego.y, radius_m + around::REMOVE_MARGIN_M)?
            .into_iter()
            .filter(|r| r.id.starts_with(PEDESTRIAN_PREFIX))
            .map(|r| (r.id, Vec2::new(r.front_x, r.front_y)));
        let (keep, mut within) = around::keep_near(near, ego, radius_m);
        for id in sumo.person_ids()? {
            if id.starts_with(PEDESTRIAN_PREFIX) && !keep.contains(&id) {
                sumo.remove_person(&id)?;
            }
        }
        self.alive = keep.len();
        let target =
            (self.target as f64 * self.places.share_within(ego, radius_m)).round() as usize;
        let clear_m = if self.next_id == 0 {
            0.0
        } else {
            around::CLEAR_OF_EGO_M
        };
        if within >= target {
            return Ok(());
        }
        let ring = self.places.ring(ego, clear_m, radius_m);
        // People stand about still: a moving ego meets those ahead and leaves those behind.
        let motion = last_ego.map_or(Vec2::new(0.0, 0.0), |last| ego - last);
        let mut failures = 0;
        while within < target && failures < ROUTE_TRIES && self.sidewalks.len() > 1 {
            let start = self.places.pick_ahead(&ring, motion, &mut self.rng);
            let spawned = match start {
                Some(start) => {
                    let to = self.rng.random_range(0..self.sidewalks.len());
                    let arrival_share: f64 = self.rng.random_range(0.05..0.95);
                    self.add(sumo, start.index, start.share, to, arrival_share)?
                }
                None => false,
            };
            if spawned {
                self.alive += 1;
                within += 1;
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
        if from == to || distance_to_polyline(&self.sidewalks[from].shape, ego) < clear_m {
            return Ok(false);
        }
        self.add(sumo, from, depart_share, to, arrival_share)
    }

    /// Adds a walk from sidewalk `from` (at `depart_share` of its length) to sidewalk `to`;
    /// false when they are one or SUMO's pedestrian model cannot walk between them.
    fn add(
        &mut self,
        sumo: &mut Sumo,
        from: usize,
        depart_share: f64,
        to: usize,
        arrival_share: f64,
    ) -> Result<bool> {
        let (origin, destination) = (&self.sidewalks[from], &self.sidewalks[to]);
        if from == to {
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
