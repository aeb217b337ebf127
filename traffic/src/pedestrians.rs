//! Pedestrians: seeded SUMO persons that walk the network's sidewalks, walking areas and
//! crossings (never along a road without a sidewalk) (SUMO's own pedestrian model: they keep to walkable lanes, wait at signalised
//! crossings and take the right of way at unsignalised ones), replaced when they arrive so the
//! count holds; or, with a radius, only around the ego ([`crate::around`]). A network without
//! sidewalks has none.

use std::collections::HashMap;

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::around::{self, Places};
use crate::drift::{DRIFT_WALKS, Drift, Walk, Walked};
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
    /// With a radius: how a town-wide crowd would spread as it walks (sampled at the first
    /// upkeep) and how far along its sidewalks it has walked since.
    drift: Option<(Drift, Walked)>,
    seed: u64,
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
            // along); as it walks it gathers where its walks cross, which `drift` follows.
            places: Places::new(sidewalks.iter().map(|s| s.shape.clone()).collect())
                .weighted(vec![1.0; sidewalks.len()]),
            sidewalks,
            network: WalkNetwork::new(map),
            radius_m,
            drift: None,
            seed,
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
    /// its margin, then adds walks until the radius holds the share of the target that a
    /// town-wide crowd would have there by now ([`Drift`]), starting between
    /// [`around::CLEAR_OF_EGO_M`] and the radius (the first fill anywhere within it).
    fn maintain_around(&mut self, sumo: &mut Sumo, ego: Vec2, radius_m: f64) -> Result<()> {
        let near: Vec<_> = sumo
            .persons_near(ego.x, ego.y, radius_m + around::REMOVE_MARGIN_M)?
            .into_iter()
            .filter(|r| r.id.starts_with(PEDESTRIAN_PREFIX))
            .collect();
        // The walks of a town-wide crowd are followed at the pace the people here keep along
        // sidewalks (the last pace seen while nobody is here): standing at crossings and
        // walking over them and the walking areas take their time too (town-wide in the grid
        // town, 0.86 m/s of a 1.39 m/s walking speed).
        let now_s = sumo.time_s()?;
        if let Some((_, walked)) = &mut self.drift {
            let on_sidewalks_mps: f64 = near
                .iter()
                .filter(|r| !r.lane_id.starts_with(':'))
                .map(|r| r.speed_mps)
                .sum();
            let pace_mps = (!near.is_empty()).then(|| on_sidewalks_mps / near.len() as f64);
            walked.advance(now_s, pace_mps);
        } else {
            self.drift = Some((self.sample_drift(sumo)?, Walked::since(now_s)));
        }
        let near = near
            .into_iter()
            .map(|r| (r.id, Vec2::new(r.front_x, r.front_y)));
        let (keep, mut within) = around::keep_near(near, ego, radius_m);
        for id in sumo.person_ids()? {
            if id.starts_with(PEDESTRIAN_PREFIX) && !keep.contains(&id) {
                sumo.remove_person(&id)?;
            }
        }
        self.alive = keep.len();
        // The crowd gathers where its walks cross: the radius holds the share of it that a
        // town-wide crowd would have there now.
        let even_share = self.places.share_within(ego, radius_m);
        let share = self.drift.as_ref().map_or(even_share, |(drift, walked)| {
            drift.share_within(&self.places, ego, radius_m, walked.m, even_share)
        });
        let target = (self.target as f64 * share).round() as usize;
        let clear_m = if self.next_id == 0 {
            0.0
        } else {
            around::CLEAR_OF_EGO_M
        };
        if within >= target {
            return Ok(());
        }
        let ring = self.places.ring(ego, clear_m, radius_m);
        let mut failures = 0;
        while within < target && failures < ROUTE_TRIES && self.sidewalks.len() > 1 {
            let start = self.places.pick(&ring, &mut self.rng);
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

    /// Walks of a town-wide crowd, drawn as [`Pedestrians::spawn`] draws them (anywhere: the
    /// crowd's first fill), to follow how it spreads ([`Drift`]). A walk's sidewalks too short
    /// to start from are passed over.
    fn sample_drift(&self, sumo: &mut Sumo) -> Result<Drift> {
        let n = self.sidewalks.len();
        let index: HashMap<&str, usize> = self
            .sidewalks
            .iter()
            .enumerate()
            .map(|(i, s)| (s.edge_id.as_str(), i))
            .collect();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0x6472_6966_7477_616b);
        let mut walks = Vec::with_capacity(DRIFT_WALKS);
        // Walks that cannot be walked are drawn again, as the crowd's are; a net where few
        // can be is given up on after as many failures as walks.
        let mut failures = 0;
        while n > 1 && walks.len() < DRIFT_WALKS && failures < DRIFT_WALKS {
            let (from, to, from_share, to_share) = draw_walk(&mut rng, n);
            let Some(edges) = self.walkable(sumo, from, to)? else {
                failures += 1;
                continue;
            };
            let places: Vec<_> = edges
                .iter()
                .filter_map(|e| index.get(e.as_str()).map(|&i| self.places.ends(i)))
                .collect();
            // Along the sidewalks' centre-lines, as the walks are followed.
            let length_m = |i: usize| self.places.ends(i).2;
            let walk = Walk::through(
                &places,
                from_share * length_m(from),
                to_share * length_m(to),
            );
            match walk {
                Some(walk) => walks.push(walk),
                None => failures += 1,
            }
        }
        Ok(Drift::new(walks))
    }

    fn spawn(&mut self, sumo: &mut Sumo, ego: Vec2, clear_m: f64) -> Result<bool> {
        let (from, to, depart_share, arrival_share) =
            draw_walk(&mut self.rng, self.sidewalks.len());
        if from == to || distance_to_polyline(&self.sidewalks[from].shape, ego) < clear_m {
            return Ok(false);
        }
        self.add(sumo, from, depart_share, to, arrival_share)
    }

    /// The edges of a walk from sidewalk `from` to sidewalk `to`; `None` when they are one or
    /// SUMO's pedestrian model cannot walk between them (crate::walks).
    fn walkable(&self, sumo: &mut Sumo, from: usize, to: usize) -> Result<Option<Vec<String>>> {
        if from == to {
            return Ok(None);
        }
        let edges = sumo.find_walk(&self.sidewalks[from].edge_id, &self.sidewalks[to].edge_id)?;
        Ok(self.network.can_walk(&edges).then_some(edges))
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
        let Some(edges) = self.walkable(sumo, from, to)? else {
            return Ok(false);
        };
        let (origin, destination) = (&self.sidewalks[from], &self.sidewalks[to]);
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

/// A walk's start and end among `n` sidewalks and where along each, as shares of its length:
/// (from, to, departure share, arrival share), each sidewalk as likely.
fn draw_walk(rng: &mut ChaCha8Rng, n: usize) -> (usize, usize, f64, f64) {
    let (from, to) = (rng.random_range(0..n), rng.random_range(0..n));
    (
        from,
        to,
        rng.random_range(0.05..0.95),
        rng.random_range(0.05..0.95),
    )
}
