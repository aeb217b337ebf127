//! Background traffic: seeded SUMO vehicles spread over the network, sized like the CARLA
//! fleet (one vehicle type per catalogue car), replaced when they finish so the count holds.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::Result;
use crate::sumo::{NewVehicle, Sumo, VehicleShape};
use mvdata_sim::RoadMap;
use mvdata_sim::geometry::{Vec2, distance_to_polyline};

/// Prefix of background vehicle ids (the ego is never among them).
pub const BACKGROUND_PREFIX: &str = "bg.";
/// Destinations tried per new vehicle before giving up on it this step.
const ROUTE_TRIES: usize = 20;

/// The SUMO vehicle class of every background vehicle (they depart only from edges with a lane
/// that allows it).
const BACKGROUND_VCLASS: &str = "passenger";
/// New vehicles start on edges no nearer the ego than this, m.
pub const SPAWN_CLEAR_OF_EGO_M: f64 = 50.0;

/// The background fleet.
#[derive(Debug)]
pub struct BackgroundTraffic {
    target: usize,
    rng: ChaCha8Rng,
    next_id: u64,
    alive: usize,
    /// Origin edges, each with a lane's centre-line (to keep new vehicles away from the ego).
    edges: Vec<(String, Vec<Vec2>)>,
    vtypes: Vec<String>,
}

impl BackgroundTraffic {
    /// Registers one SUMO vehicle type per catalogue car and prepares `target` vehicles.
    pub fn new(sumo: &mut Sumo, map: &RoadMap, target: usize, seed: u64) -> Result<Self> {
        let mut vtypes = Vec::new();
        for (i, profile) in mvdata_schemas::catalogue().iter().enumerate() {
            let id = format!("{BACKGROUND_PREFIX}{}", profile.id);
            let e = &profile.extent;
            // A fixed palette by catalogue position keeps renders deterministic.
            let shade = (37 * i % 200) as u8 + 40;
            sumo.add_vehicle_type(
                &id,
                VehicleShape {
                    length_m: e.length_m,
                    width_m: e.width_m,
                    height_m: e.height_m,
                    min_gap_m: 2.5,
                    vclass: BACKGROUND_VCLASS,
                    color: [shade, 255 - shade, (i * 53 % 255) as u8],
                },
            )?;
            vtypes.push(id);
        }
        // Each edge once (with its first such lane), in the map's (id) order.
        let mut seen = std::collections::BTreeSet::new();
        let edges: Vec<(String, Vec<Vec2>)> = map
            .lanes
            .iter()
            .filter(|l| !l.internal && l.allows(BACKGROUND_VCLASS) && l.length_m > 15.0)
            .filter(|l| seen.insert(l.edge_id.as_str()))
            .map(|l| (l.edge_id.clone(), l.shape.clone()))
            .collect();
        Ok(BackgroundTraffic {
            target,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6261_636b_6772_6f75),
            next_id: 0,
            alive: 0,
            edges,
            vtypes,
        })
    }

    /// Vehicles that exist (driving, or waiting to be inserted).
    pub fn alive(&self) -> usize {
        self.alive
    }

    /// Counts the fleet (driving or waiting for insertion) and adds vehicles up to the target,
    /// none on an edge within `SPAWN_CLEAR_OF_EGO_M` of the ego at `ego` (SUMO inserts at full
    /// speed into what it thinks is a free lane, and it sees the ego as one point in one lane,
    /// not a body that may reach into the next). Vehicles that finished their route are gone
    /// from both lists, so they get replaced.
    pub fn maintain(&mut self, sumo: &mut Sumo, ego: Vec2) -> Result<()> {
        let mut alive = sumo.vehicle_ids()?;
        alive.extend(sumo.pending_ids()?);
        self.alive = alive
            .iter()
            .filter(|id| id.starts_with(BACKGROUND_PREFIX))
            .count();
        let mut failures = 0;
        while self.alive < self.target && failures < ROUTE_TRIES && self.edges.len() > 1 {
            if self.spawn(sumo, ego)? {
                self.alive += 1;
            } else {
                failures += 1;
            }
        }
        Ok(())
    }

    /// Vehicles added since the start (replacements included).
    pub fn spawned(&self) -> u64 {
        self.next_id
    }

    fn spawn(&mut self, sumo: &mut Sumo, ego: Vec2) -> Result<bool> {
        let (from, shape) = &self.edges[self.rng.random_range(0..self.edges.len())];
        let (to, _) = &self.edges[self.rng.random_range(0..self.edges.len())];
        let vtype = &self.vtypes[self.rng.random_range(0..self.vtypes.len())];
        if from == to || distance_to_polyline(shape, ego) < SPAWN_CLEAR_OF_EGO_M {
            return Ok(false);
        }
        let edges = sumo.find_route(from, to, vtype)?;
        if edges.len() < 2 {
            return Ok(false);
        }
        let n = self.next_id;
        self.next_id += 1;
        let route = format!("{BACKGROUND_PREFIX}route{n}");
        let id = format!("{BACKGROUND_PREFIX}{n}");
        sumo.add_route(&route, &edges)?;
        sumo.add_vehicle(&NewVehicle {
            id: &id,
            route: &route,
            vtype,
            depart_lane: "random",
            depart_pos: "random_free",
            depart_speed: "max",
        })?;
        Ok(true)
    }
}
