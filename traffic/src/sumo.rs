//! The safe handle on the process's one libsumo simulation. Every call into the FFI goes
//! through `Sumo`, which exists at most once per process (libsumo is a singleton) and takes
//! `&mut self` so calls are serialised. Closing is explicit ([`Sumo::close`]) or on drop.

use std::marker::PhantomData;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Result, TrafficError};
use crate::ffi::bridge as ffi;

pub(crate) use crate::ffi::bridge::{
    LinkInfo, PersonAt, StandingVehicle, TlsLink, TlsPhase, VehicleReadout, XY,
};

/// Whether a simulation is loaded in this process.
static LOADED: AtomicBool = AtomicBool::new(false);

/// How a simulation is started.
#[derive(Debug, Clone, PartialEq)]
pub struct SumoConfig {
    pub net_file: PathBuf,
    pub step_length_s: f64,
    /// SUMO's own random seed (departures, driver imperfection).
    pub seed: u64,
    /// Further SUMO options, passed as they are.
    pub extra_args: Vec<String>,
}

impl SumoConfig {
    /// The options that suit an externally driven ego: fixed 20 Hz steps, no collision
    /// detection, no teleporting, the sublane model (1.75 m), no console chatter.
    pub fn new(net_file: impl Into<PathBuf>, seed: u64) -> Self {
        SumoConfig {
            net_file: net_file.into(),
            step_length_s: mvdata_sim::STEP_LENGTH_S,
            seed,
            extra_args: Vec::new(),
        }
    }

    fn args(&self) -> Vec<String> {
        let mut args: Vec<String> = [
            "--net-file",
            &self.net_file.display().to_string(),
            "--step-length",
            &self.step_length_s.to_string(),
            "--seed",
            &self.seed.to_string(),
            // SUMO's collision detection only reported collisions (action `warn`, its warnings
            // off), and nothing read them: our infraction monitor finds the ego's own. It was
            // 12 % of SUMO's step (its junction check: every vehicle's shape against the
            // others'), and episodes are byte-identical without it (docs/traffic.md).
            "--collision.action",
            "none",
            "--time-to-teleport",
            "-1",
            // SUMO's sublane model, at half a lane: a vehicle changing lanes occupies both
            // lanes, so the vehicles behind it in either lane see it. Our ego moves sideways
            // over a second or more; without it, SUMO had it in one lane only, and followers in
            // the other drove into it (clean episodes on a two-lane roundabout 46 -> 77 %, on
            // SUMO's fokr_bs junction 64 -> 85 %; 0.8 m gave 79 and 81 % at a higher cost:
            // docs/traffic.md).
            "--lateral-resolution",
            "1.75",
            "--no-step-log",
            "--no-warnings",
            "--verbose",
            "false",
            "--duration-log.disable",
            "--begin",
            "0",
        ]
        .map(String::from)
        .into();
        args.extend(self.extra_args.iter().cloned());
        args
    }
}

/// How [`Sumo::move_to_xy`] maps a position to the network (libsumo's `keepRoute`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XyMapping {
    /// Onto the nearest lane of any edge within the match radius, at the given lateral
    /// offset in the sublane model (keepRoute 0; SUMO replaces the route when that edge is
    /// not on it). Fails when no lane is that near.
    NearestLane,
    /// Exactly where given, even off the road network (keepRoute 2).
    Anywhere,
}

impl XyMapping {
    fn keep_route(self) -> i32 {
        match self {
            XyMapping::NearestLane => 0,
            XyMapping::Anywhere => 2,
        }
    }
}

/// The loaded simulation. Not `Sync`: one thread at a time.
#[derive(Debug)]
pub struct Sumo {
    open: bool,
    _not_sync: PhantomData<std::cell::Cell<()>>,
}

fn sumo_err(call: &'static str) -> impl FnOnce(cxx::Exception) -> TrafficError {
    move |e| TrafficError::Sumo {
        call,
        message: e.what().trim().to_owned(),
    }
}

fn vehicle_err(call: &'static str, id: &str) -> impl FnOnce(cxx::Exception) -> TrafficError {
    let id = id.to_owned();
    move |e| {
        if e.what().contains("is not known") {
            TrafficError::UnknownVehicle(id)
        } else {
            sumo_err(call)(e)
        }
    }
}

impl Sumo {
    /// Loads a network. Fails with [`TrafficError::AlreadyRunning`] while another simulation
    /// is loaded in this process, and with [`TrafficError::NetMissing`] for a missing file.
    pub fn start(config: &SumoConfig) -> Result<Sumo> {
        if !config.net_file.is_file() {
            return Err(TrafficError::NetMissing(config.net_file.clone()));
        }
        crate::net_check::check_net_file(&config.net_file)?;
        if LOADED
            .compare_exchange(false, true, Ordering::AcqRel, Ordering::Acquire)
            .is_err()
        {
            return Err(TrafficError::AlreadyRunning);
        }
        if let Err(e) = ffi::sim_load(&config.args()) {
            // libsumo leaves nothing loaded after a failed load.
            let _ = ffi::sim_close();
            LOADED.store(false, Ordering::Release);
            return Err(sumo_err("load")(e));
        }
        Ok(Sumo {
            open: true,
            _not_sync: PhantomData,
        })
    }

    /// Closes the simulation, reporting SUMO's error if closing fails.
    pub fn close(mut self) -> Result<()> {
        self.open = false;
        let result = ffi::sim_close().map_err(sumo_err("close"));
        LOADED.store(false, Ordering::Release);
        result
    }

    pub fn step(&mut self) -> Result<()> {
        ffi::sim_step().map_err(sumo_err("step"))
    }

    pub fn time_s(&mut self) -> Result<f64> {
        ffi::sim_time().map_err(sumo_err("time"))
    }

    /// The network's bounding box: (min, max).
    pub(crate) fn net_boundary(&mut self) -> Result<(XY, XY)> {
        let b = ffi::sim_net_boundary().map_err(sumo_err("net boundary"))?;
        match b.as_slice() {
            [min, max, ..] => Ok((*min, *max)),
            _ => Err(TrafficError::Sumo {
                call: "net boundary",
                message: format!("expected two corners, got {}", b.len()),
            }),
        }
    }

    /// Vehicles added but not yet inserted into the network.
    pub fn pending_ids(&mut self) -> Result<Vec<String>> {
        ffi::sim_pending_ids().map_err(sumo_err("pending ids"))
    }

    /// The fastest route between two edges for a vehicle type (empty when unreachable).
    pub fn find_route(
        &mut self,
        from_edge: &str,
        to_edge: &str,
        vtype: &str,
    ) -> Result<Vec<String>> {
        ffi::sim_find_route(from_edge, to_edge, vtype).map_err(sumo_err("find route"))
    }

    pub fn add_route(&mut self, id: &str, edges: &[String]) -> Result<()> {
        ffi::route_add(id, &edges.to_vec()).map_err(sumo_err("add route"))
    }

    /// A new vehicle type copied from SUMO's default passenger car, with its own size.
    pub fn add_vehicle_type(&mut self, id: &str, shape: VehicleShape) -> Result<()> {
        ffi::vtype_copy("DEFAULT_VEHTYPE", id).map_err(sumo_err("copy vehicle type"))?;
        ffi::vtype_set_shape(
            id,
            shape.length_m,
            shape.width_m,
            shape.height_m,
            shape.min_gap_m,
        )
        .map_err(sumo_err("set vehicle type shape"))?;
        ffi::vtype_set_vclass(id, shape.vclass).map_err(sumo_err("set vehicle class"))?;
        let [r, g, b] = shape.color;
        ffi::vtype_set_color(id, r, g, b).map_err(sumo_err("set vehicle colour"))
    }

    /// Changes a vehicle type's width (every vehicle of the type at once).
    pub fn set_vehicle_type_width(&mut self, id: &str, width_m: f64) -> Result<()> {
        ffi::vtype_set_width(id, width_m).map_err(sumo_err("set vehicle type width"))
    }

    pub fn add_vehicle(&mut self, v: &NewVehicle<'_>) -> Result<()> {
        ffi::vehicle_add(
            v.id,
            v.route,
            v.vtype,
            v.depart_lane,
            v.depart_pos,
            v.depart_speed,
        )
        .map_err(sumo_err("add vehicle"))
    }

    pub fn vehicle_ids(&mut self) -> Result<Vec<String>> {
        ffi::vehicle_ids().map_err(sumo_err("vehicle ids"))
    }

    pub fn vehicle_count(&mut self) -> Result<usize> {
        ffi::vehicle_count()
            .map(|n| n.max(0) as usize)
            .map_err(sumo_err("vehicle count"))
    }

    /// Places a vehicle at a front-bumper position and SUMO angle, mapped to the network as
    /// `mapping` says (libsumo's `moveToXY` and its `keepRoute`). `edge` and `lane` are hints,
    /// and lanes are searched only within `match_radius_m` (SUMO's default of 100 m makes this
    /// call cost a quarter of a step).
    pub fn move_to_xy(
        &mut self,
        id: &str,
        hint: (&str, i32),
        front: XY,
        angle_deg: f64,
        match_radius_m: f64,
        mapping: XyMapping,
    ) -> Result<()> {
        ffi::vehicle_move_to_xy(
            id,
            hint.0,
            hint.1,
            front.x,
            front.y,
            angle_deg,
            mapping.keep_route(),
            match_radius_m,
        )
        .map_err(vehicle_err("move vehicle", id))
    }

    /// Takes a vehicle out of SUMO's control: no safety checks, no lane changes.
    pub fn make_externally_driven(&mut self, id: &str) -> Result<()> {
        ffi::vehicle_set_speed_mode(id, 0).map_err(vehicle_err("set speed mode", id))?;
        ffi::vehicle_set_lane_change_mode(id, 0).map_err(vehicle_err("set lane change mode", id))
    }

    pub fn set_speed(&mut self, id: &str, speed_mps: f64) -> Result<()> {
        ffi::vehicle_set_speed(id, speed_mps).map_err(vehicle_err("set speed", id))
    }

    /// SUMO's speed mode of a vehicle (TraCI's bits: 31 checks everything).
    pub fn set_speed_mode(&mut self, id: &str, mode: i32) -> Result<()> {
        ffi::vehicle_set_speed_mode(id, mode).map_err(vehicle_err("set speed mode", id))
    }

    /// SUMO's lane-change mode of a vehicle (TraCI's bits: 1621 is its default).
    pub fn set_lane_change_mode(&mut self, id: &str, mode: i32) -> Result<()> {
        ffi::vehicle_set_lane_change_mode(id, mode).map_err(vehicle_err("set lane change mode", id))
    }

    /// Makes a vehicle change to the lane of `lane_index` on its edge within `duration_s`.
    pub fn change_lane(&mut self, id: &str, lane_index: usize, duration_s: f64) -> Result<()> {
        ffi::vehicle_change_lane(id, lane_index as i32, duration_s)
            .map_err(vehicle_err("change lane", id))
    }

    /// Slows a vehicle to `speed_mps` over `duration_s` (within its deceleration limits
    /// where its speed mode regards them).
    pub fn slow_down(&mut self, id: &str, speed_mps: f64, duration_s: f64) -> Result<()> {
        ffi::vehicle_slow_down(id, speed_mps, duration_s).map_err(vehicle_err("slow down", id))
    }

    /// Every vehicle that stands (slower than 0.1 m/s), with its leader and whether its light
    /// lets it go.
    pub(crate) fn vehicles_standing(&mut self) -> Result<Vec<StandingVehicle>> {
        ffi::vehicles_standing().map_err(sumo_err("standing vehicles"))
    }

    pub fn remove_vehicle(&mut self, id: &str) -> Result<()> {
        ffi::vehicle_remove(id).map_err(vehicle_err("remove vehicle", id))
    }

    pub(crate) fn vehicle(&mut self, id: &str) -> Result<VehicleReadout> {
        ffi::vehicle_readout(id).map_err(vehicle_err("read vehicle", id))
    }

    /// A vehicle's front-bumper position (one cheap call; fails for an unknown vehicle).
    pub(crate) fn vehicle_front(&mut self, id: &str) -> Result<XY> {
        ffi::vehicle_front(id).map_err(vehicle_err("read vehicle position", id))
    }

    /// Every vehicle whose front bumper lies within `radius + 20 m` of a point.
    pub(crate) fn vehicles_near(
        &mut self,
        x: f64,
        y: f64,
        radius_m: f64,
    ) -> Result<Vec<VehicleReadout>> {
        ffi::vehicles_near(x, y, radius_m).map_err(sumo_err("vehicles near"))
    }

    /// The edges of a walk from one edge to another (sidewalks, crossings and walking areas),
    /// empty when there is none on foot.
    pub fn find_walk(&mut self, from_edge: &str, to_edge: &str) -> Result<Vec<String>> {
        ffi::sim_find_walk(from_edge, to_edge).map_err(sumo_err("find walk"))
    }

    /// A person of a SUMO type (e.g. `DEFAULT_PEDTYPE`) that walks `edges` from `depart_pos_m`
    /// on the first to `arrival_pos_m` on the last, from now on.
    pub fn add_walking_person(
        &mut self,
        id: &str,
        vtype: &str,
        edges: &[String],
        depart_pos_m: f64,
        arrival_pos_m: f64,
    ) -> Result<()> {
        ffi::person_add_walk(id, vtype, &edges.to_vec(), depart_pos_m, arrival_pos_m)
            .map_err(sumo_err("add person"))
    }

    /// The persons in the simulation.
    pub fn person_ids(&mut self) -> Result<Vec<String>> {
        ffi::person_ids().map_err(sumo_err("person ids"))
    }

    /// The persons whose id starts with `prefix` that stand (slower than 0.1 m/s), and where.
    pub(crate) fn persons_standing(&mut self, prefix: &str) -> Result<Vec<PersonAt>> {
        ffi::persons_standing(prefix).map_err(sumo_err("standing persons"))
    }

    pub fn remove_person(&mut self, id: &str) -> Result<()> {
        ffi::person_remove(id).map_err(vehicle_err("remove person", id))
    }

    /// Every person within `radius + 1 m` of a point (`front_x/y` is the person's position).
    pub(crate) fn persons_near(
        &mut self,
        x: f64,
        y: f64,
        radius_m: f64,
    ) -> Result<Vec<VehicleReadout>> {
        ffi::persons_near(x, y, radius_m).map_err(sumo_err("persons near"))
    }

    pub fn lane_ids(&mut self) -> Result<Vec<String>> {
        ffi::lane_ids().map_err(sumo_err("lane ids"))
    }

    /// Everything the road map needs of one lane.
    pub(crate) fn lane(&mut self, id: &str) -> Result<LaneData> {
        let read = || -> Result<LaneData, cxx::Exception> {
            Ok(LaneData {
                edge_id: ffi::lane_edge(id)?,
                shape: ffi::lane_shape(id)?,
                width_m: ffi::lane_width(id)?,
                length_m: ffi::lane_length(id)?,
                max_speed_mps: ffi::lane_max_speed(id)?,
                allowed: ffi::lane_allowed(id)?,
                disallowed: ffi::lane_disallowed(id)?,
                links: ffi::lane_links(id)?,
            })
        };
        read().map_err(sumo_err("read lane"))
    }

    pub fn edge_ids(&mut self) -> Result<Vec<String>> {
        ffi::edge_ids().map_err(sumo_err("edge ids"))
    }

    pub fn edge_junctions(&mut self, id: &str) -> Result<(String, String)> {
        Ok((
            ffi::edge_from_junction(id).map_err(sumo_err("edge junctions"))?,
            ffi::edge_to_junction(id).map_err(sumo_err("edge junctions"))?,
        ))
    }

    pub fn edge_lane_count(&mut self, id: &str) -> Result<usize> {
        ffi::edge_lane_count(id)
            .map(|n| n.max(0) as usize)
            .map_err(sumo_err("edge lane count"))
    }

    pub fn junction_ids(&mut self) -> Result<Vec<String>> {
        ffi::junction_ids().map_err(sumo_err("junction ids"))
    }

    pub(crate) fn junction_shape(&mut self, id: &str) -> Result<Vec<XY>> {
        ffi::junction_shape(id).map_err(sumo_err("junction shape"))
    }

    pub fn traffic_light_ids(&mut self) -> Result<Vec<String>> {
        ffi::tls_ids().map_err(sumo_err("traffic light ids"))
    }

    /// The signal string of a traffic light (one character per link index, e.g. `GGrryy`).
    pub fn traffic_light_state(&mut self, id: &str) -> Result<String> {
        ffi::tls_state(id).map_err(sumo_err("traffic light state"))
    }

    /// Overrides a light's signals (SUMO keeps the state until its program would switch it).
    pub fn set_traffic_light_state(&mut self, id: &str, state: &str) -> Result<()> {
        ffi::tls_set_state(id, state).map_err(sumo_err("set traffic light state"))
    }

    pub(crate) fn traffic_light_links(&mut self, id: &str) -> Result<Vec<TlsLink>> {
        ffi::tls_links(id).map_err(sumo_err("traffic light links"))
    }

    /// The phases of the program a traffic light runs.
    pub(crate) fn traffic_light_phases(&mut self, id: &str) -> Result<Vec<TlsPhase>> {
        ffi::tls_phases(id).map_err(sumo_err("traffic light phases"))
    }
}

impl Drop for Sumo {
    fn drop(&mut self) {
        if self.open {
            let _ = ffi::sim_close();
            LOADED.store(false, Ordering::Release);
        }
    }
}

/// Size and class of a SUMO vehicle type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleShape {
    pub length_m: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub min_gap_m: f64,
    pub vclass: &'static str,
    pub color: [u8; 3],
}

/// Arguments of [`Sumo::add_vehicle`] (SUMO's own value syntax for depart attributes).
#[derive(Debug, Clone, Copy)]
pub struct NewVehicle<'a> {
    pub id: &'a str,
    pub route: &'a str,
    pub vtype: &'a str,
    pub depart_lane: &'a str,
    pub depart_pos: &'a str,
    pub depart_speed: &'a str,
}

/// One lane as SUMO reports it.
#[derive(Debug, Clone)]
pub(crate) struct LaneData {
    pub edge_id: String,
    pub shape: Vec<XY>,
    pub width_m: f64,
    pub length_m: f64,
    pub max_speed_mps: f64,
    pub allowed: Vec<String>,
    pub disallowed: Vec<String>,
    pub links: Vec<LinkInfo>,
}
