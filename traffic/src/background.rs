//! Background traffic: seeded SUMO vehicles spread over the network, sized like the CARLA
//! fleet (one vehicle type per catalogue car), replaced when they finish so the count holds;
//! or, with a radius, only around the ego ([`crate::around`]).

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::around::{self, OCCUPANCY_TRIPS, Places, Ring};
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
    /// ... and their lengths in SUMO, m.
    lengths_m: Vec<f64>,
    vtypes: Vec<String>,
    /// The fleet lives within this radius of the ego (`None`: over the whole town), m.
    radius_m: Option<f64>,
    /// The origin edges' centre-lines, to start vehicles around the ego from.
    places: Places,
}

impl BackgroundTraffic {
    /// Registers one SUMO vehicle type per catalogue car and prepares `target` vehicles over
    /// the town, or with `radius_m` the share of them the lanes within it of the ego take.
    pub fn new(
        sumo: &mut Sumo,
        map: &RoadMap,
        target: usize,
        seed: u64,
        radius_m: Option<f64>,
    ) -> Result<Self> {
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
        let lanes: Vec<_> = map
            .lanes
            .iter()
            .filter(|l| !l.internal && l.allows(BACKGROUND_VCLASS) && l.length_m > 15.0)
            .filter(|l| seen.insert(l.edge_id.as_str()))
            .collect();
        let edges: Vec<(String, Vec<Vec2>)> = lanes
            .iter()
            .map(|l| (l.edge_id.clone(), l.shape.clone()))
            .collect();
        let mut places = Places::new(edges.iter().map(|(_, shape)| shape.clone()).collect());
        if radius_m.is_some() {
            let index: std::collections::HashMap<&str, usize> = edges
                .iter()
                .enumerate()
                .map(|(i, (id, _))| (id.as_str(), i))
                .collect();
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6f63_6375_7061_6e63);
            let weights = around::occupancy(
                &places.lengths_m(),
                OCCUPANCY_TRIPS,
                &mut rng,
                |from, to| {
                    let route = sumo.find_route(&edges[from].0, &edges[to].0, &vtypes[0])?;
                    Ok::<_, crate::TrafficError>(
                        route
                            .iter()
                            .filter_map(|e| index.get(e.as_str()).copied())
                            .collect(),
                    )
                },
            )?;
            places = places.weighted(weights);
        }
        Ok(BackgroundTraffic {
            target,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6261_636b_6772_6f75),
            next_id: 0,
            alive: 0,
            lengths_m: lanes.iter().map(|l| l.length_m).collect(),
            places,
            edges,
            vtypes,
            radius_m,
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
        if let Some(radius_m) = self.radius_m {
            return self.maintain_around(sumo, ego, radius_m);
        }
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

    /// [`BackgroundTraffic::maintain`] around the ego: removes the vehicles beyond the radius
    /// and its margin (and those SUMO has not found room to insert since the last upkeep),
    /// then adds vehicles until the radius holds the share of the target its lanes take,
    /// starting between [`around::CLEAR_OF_EGO_M`] and the radius (the first fill from
    /// `SPAWN_CLEAR_OF_EGO_M`).
    fn maintain_around(&mut self, sumo: &mut Sumo, ego: Vec2, radius_m: f64) -> Result<()> {
        let near = sumo
            .vehicles_near(ego.x, ego.y, radius_m + around::REMOVE_MARGIN_M)?
            .into_iter()
            .filter(|r| r.id.starts_with(BACKGROUND_PREFIX))
            .map(|r| (r.id, Vec2::new(r.front_x, r.front_y)));
        let (keep, mut within) = around::keep_near(near, ego, radius_m);
        for id in sumo.vehicle_ids()? {
            if id.starts_with(BACKGROUND_PREFIX) && !keep.contains(&id) {
                sumo.remove_vehicle(&id)?;
            }
        }
        for id in sumo.pending_ids()? {
            if id.starts_with(BACKGROUND_PREFIX) {
                sumo.remove_vehicle(&id)?;
            }
        }
        self.alive = keep.len();
        let target =
            (self.target as f64 * self.places.share_within(ego, radius_m)).round() as usize;
        let clear_m = if self.next_id == 0 {
            SPAWN_CLEAR_OF_EGO_M
        } else {
            around::CLEAR_OF_EGO_M
        };
        if within >= target {
            return Ok(());
        }
        let ring = self.places.ring(ego, clear_m, radius_m);
        let mut failures = 0;
        while within < target && failures < ROUTE_TRIES && self.edges.len() > 1 {
            if self.spawn_around(sumo, &ring)? {
                self.alive += 1;
                within += 1;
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

    /// A vehicle starting in `ring` round the ego, to a random edge.
    fn spawn_around(&mut self, sumo: &mut Sumo, ring: &Ring) -> Result<bool> {
        let Some(start) = self.places.pick(ring, &mut self.rng) else {
            return Ok(false);
        };
        let to = self.rng.random_range(0..self.edges.len());
        let vtype = self.rng.random_range(0..self.vtypes.len());
        if to == start.index {
            return Ok(false);
        }
        let depart_pos = format!("{:.2}", start.share * self.lengths_m[start.index]);
        let (from, to, vtype) = (
            self.edges[start.index].0.clone(),
            self.edges[to].0.clone(),
            self.vtypes[vtype].clone(),
        );
        self.add(sumo, &from, &to, &vtype, &depart_pos)
    }

    fn spawn(&mut self, sumo: &mut Sumo, ego: Vec2) -> Result<bool> {
        let (from, shape) = &self.edges[self.rng.random_range(0..self.edges.len())];
        let (to, _) = &self.edges[self.rng.random_range(0..self.edges.len())];
        let vtype = &self.vtypes[self.rng.random_range(0..self.vtypes.len())];
        if from == to || distance_to_polyline(shape, ego) < SPAWN_CLEAR_OF_EGO_M {
            return Ok(false);
        }
        let (from, to, vtype) = (from.clone(), to.clone(), vtype.clone());
        self.add(sumo, &from, &to, &vtype, "random_free")
    }

    /// Adds a vehicle of `vtype` from edge `from` (at `depart_pos`) to `to`; false when SUMO
    /// knows no route between them.
    fn add(
        &mut self,
        sumo: &mut Sumo,
        from: &str,
        to: &str,
        vtype: &str,
        depart_pos: &str,
    ) -> Result<bool> {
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
            depart_pos,
            depart_speed: "max",
        })?;
        Ok(true)
    }
}
