//! One episode's traffic: SUMO loaded on a town, the road map snapshot, the ego route, the
//! background fleet, and the ego vehicle moved every step to the pose our own dynamics
//! computed, so the background traffic reacts to it.

use std::collections::BTreeMap;
use std::path::PathBuf;

use mvdata_sim::geometry::Vec2;
use mvdata_sim::geometry::heading_of_nearest_segment;
use mvdata_sim::pose::{Pose2, center_pose_from_sumo, lane_aligned_box, sumo_front_pose};
use mvdata_sim::road_map::{LaneKind, RoadMap};
use mvdata_sim::route::{EgoRoute, RouteRequest, plan_route};
use mvdata_sim::route_tracker::RouteTracker;
use mvdata_sim::scene::{ActorKind, EgoShape, LightState, NearbyActor, RouteSignalState};

use crate::background::{BACKGROUND_PREFIX, BackgroundTraffic};
use crate::error::{Result, TrafficError};
use crate::jams::{Jams, JamsCleared};
use crate::pedestrians::{PEDESTRIAN_PREFIX, Pedestrians};
use crate::scenarios::{EgoNow, ScenarioSettings, Scenarios};
use crate::sumo::{NewVehicle, Sumo, SumoConfig, VehicleShape, XyMapping};
use crate::yielding::Yielding;
use mvdata_sim::route_tracker::RouteProgress;
use mvdata_sim::scene::ScenarioEvent;

/// The ego's SUMO id.
pub const EGO_ID: &str = "ego";
const EGO_ROUTE_ID: &str = "ego.route";
const EGO_TYPE_ID: &str = "ego.type";
/// Background vehicles that finished are replaced every this many steps (0.5 s).
const BACKGROUND_UPKEEP_STEPS: u64 = 10;
/// How far from the ego SUMO looks for the lane it is on (it is placed exactly regardless).
const EGO_LANE_MATCH_RADIUS_M: f64 = 10.0;
/// Farther than this from its route, the ego's lane is not known from the route, and SUMO gets
/// the ego's own box (a policy that left the road), m.
const EGO_OFF_ROUTE_M: f64 = 3.0;
/// The ego's width in SUMO is changed when it changed by more than this, m.
const EGO_WIDTH_RESIZE_M: f64 = 0.05;
/// ... and is at most this many times the ego's width (28 degrees off its lane, a car is 1.8
/// times as wide to the lane beside it). Inside junctions it is the ego's own: SUMO's junction
/// logic, not its lanes, keeps crossing traffic apart there.
const EGO_BOX_MAX_WIDTHS: f64 = 2.0;

/// What one episode's traffic is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneConfig {
    pub net_file: PathBuf,
    pub seed: u64,
    pub background_vehicles: usize,
    /// Pedestrians walking the network's sidewalks (none on a network without).
    pub pedestrians: usize,
    /// At most this many background vehicles per km of lane cars may drive and pedestrians
    /// per km of sidewalk ([`Fleet::capped`]); 0: no cap.
    pub max_per_km: f64,
    /// The background vehicles and pedestrians live within this radius of the ego, as many as
    /// the town's counts put there ([`crate::around`]); 0: over the whole town, m.
    pub traffic_radius_m: f64,
    /// How often scenario events happen (`scenarios`).
    pub scenarios: ScenarioSettings,
    pub route_length_m: f64,
    pub ego: EgoShape,
}

/// The default of [`SceneConfig::max_per_km`]: twice the default generated town's vehicles
/// per lane-km (80 on 12.6 km) and above the benchmark's 150 there, so it caps only small
/// nets (SUMO's Ingolstadt: 2.6 lane-km, 1.3 km of sidewalk; kuehne 2.2 lane-km).
pub const DEFAULT_MAX_PER_KM: f64 = 12.0;

/// The background fleets of an episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Fleet {
    pub vehicles: usize,
    pub pedestrians: usize,
}

impl Fleet {
    /// `vehicles` and `pedestrians`, each at most `max_per_km` per km of the lanes cars may
    /// drive (junctions not counted) and of sidewalk (0: no cap).
    pub fn capped(map: &RoadMap, vehicles: usize, pedestrians: usize, max_per_km: f64) -> Fleet {
        if max_per_km <= 0.0 {
            return Fleet {
                vehicles,
                pedestrians,
            };
        }
        let km = |kind: LaneKind| {
            map.lanes
                .iter()
                .filter(|l| !l.internal && l.kind() == kind)
                .map(|l| l.length_m)
                .sum::<f64>()
                / 1000.0
        };
        let cap = |km: f64| (max_per_km * km).round() as usize;
        Fleet {
            vehicles: vehicles.min(cap(km(LaneKind::Road))),
            pedestrians: pedestrians.min(cap(km(LaneKind::Sidewalk))),
        }
    }
}

/// SUMO's vehicle signal bits (TraCI VEH_SIGNAL_*).
const SIGNAL_BLINKER_RIGHT: i32 = 1;
const SIGNAL_BLINKER_LEFT: i32 = 2;
const SIGNAL_BRAKELIGHT: i32 = 8;

/// The running traffic of one episode.
#[derive(Debug)]
pub struct TrafficScene {
    sumo: Sumo,
    pub road_map: RoadMap,
    pub route: EgoRoute,
    background: BackgroundTraffic,
    pedestrians: Pedestrians,
    jams: Jams,
    /// Background vehicles held for the ego's body where SUMO does not see it.
    yielding: Yielding,
    fleet: Fleet,
    /// The road user the ego's driver waits for, if it said ([`TrafficScene::set_ego_waits_for`]).
    ego_waits_for: Option<String>,
    /// The cars parked along the town's parking lanes (`mvdata_sim::parked`).
    parked_cars: Vec<NearbyActor>,
    scenarios: Scenarios,
    ego: EgoShape,
    /// Where the ego is along its route (for its lane's direction).
    tracker: RouteTracker,
    /// ... as of the last move.
    progress: Option<RouteProgress>,
    /// The width SUMO has for the ego now, m.
    ego_width_m: f64,
    steps: u64,
    parked: u64,
}

impl TrafficScene {
    /// Loads the town, plans the ego route, inserts the ego at the route's start and the
    /// background fleet.
    pub fn start(config: &SceneConfig) -> Result<TrafficScene> {
        crate::around::check_radius(config.traffic_radius_m)?;
        let mut sumo = Sumo::start(&SumoConfig::new(&config.net_file, config.seed))?;
        let road_map = crate::road_map::snapshot(&mut sumo)?;
        let route = plan_route(
            &road_map,
            RouteRequest {
                length_m: config.route_length_m,
                seed: config.seed,
                vclass: config.ego.vclass,
            },
        )?;
        let ego = config.ego;
        sumo.add_vehicle_type(
            EGO_TYPE_ID,
            VehicleShape {
                length_m: ego.length_m,
                width_m: ego.width_m,
                height_m: ego.height_m,
                min_gap_m: 2.5,
                vclass: ego.vclass.sumo_name(),
                color: [220, 30, 30],
            },
        )?;
        sumo.add_route(EGO_ROUTE_ID, &route.edges)?;
        let first_lane = road_map
            .lane(&route.points[0].lane_id)
            .map_or(0, |l| l.index)
            .to_string();
        sumo.add_vehicle(&NewVehicle {
            id: EGO_ID,
            route: EGO_ROUTE_ID,
            vtype: EGO_TYPE_ID,
            depart_lane: &first_lane,
            depart_pos: "0",
            depart_speed: "0",
        })?;
        sumo.make_externally_driven(EGO_ID)?;
        let fleet = Fleet::capped(
            &road_map,
            config.background_vehicles,
            config.pedestrians,
            config.max_per_km,
        );
        let radius_m = (config.traffic_radius_m > 0.0).then_some(config.traffic_radius_m);
        let mut scene = TrafficScene {
            background: BackgroundTraffic::new(
                &mut sumo,
                &road_map,
                fleet.vehicles,
                config.seed,
                radius_m,
            )?,
            pedestrians: Pedestrians::new(&road_map, fleet.pedestrians, config.seed, radius_m),
            fleet,
            ego_waits_for: None,
            jams: Jams::new(&road_map),
            yielding: Yielding::new(&road_map),
            parked_cars: mvdata_sim::parked::place(&road_map, config.seed),
            scenarios: Scenarios::new(config.scenarios, config.seed),
            sumo,
            road_map,
            route,
            ego,
            tracker: RouteTracker::new(),
            progress: None,
            ego_width_m: ego.width_m,
            steps: 0,
            parked: 0,
        };
        let start = scene.start_pose();
        scene.move_ego(start, 0.0)?;
        scene.sumo.step()?;
        scene.check_ego()?;
        scene.background.maintain(&mut scene.sumo, start.position)?;
        scene
            .pedestrians
            .maintain(&mut scene.sumo, start.position)?;
        Ok(scene)
    }

    /// Where the ego starts: its rear at the route's first point, heading along the route.
    pub fn start_pose(&self) -> Pose2 {
        self.pose_on_route(self.ego.length_m / 2.0)
    }

    /// The pose on the route centre-line at arc length `s_m` (nearest dense point).
    pub fn pose_on_route(&self, s_m: f64) -> Pose2 {
        let points = &self.route.points;
        let i = points
            .partition_point(|p| p.s_m < s_m)
            .min(points.len() - 1);
        Pose2 {
            position: points[i].position,
            yaw_rad: points[i].yaw_rad,
        }
    }

    /// The heading of the lane the ego is on at `pose`, where it is on its route and not inside
    /// a junction.
    fn lane_yaw_rad(&self, pose: Pose2, on_route: Option<usize>) -> Option<f64> {
        on_route
            .and_then(|i| self.route.points.get(i))
            .filter(|p| !p.in_junction)
            .and_then(|p| self.road_map.lane(&p.lane_id))
            .and_then(|lane| heading_of_nearest_segment(&lane.shape, pose.position))
    }

    /// The index of the route point the ego is at, or None when it is more than
    /// [`EGO_OFF_ROUTE_M`] off its route.
    fn on_route_index(&mut self, pose: Pose2) -> Option<usize> {
        let progress = self.tracker.update(&self.route, pose.position);
        self.progress = Some(progress);
        (progress.lateral_m.abs() <= EGO_OFF_ROUTE_M).then_some(progress.index)
    }

    /// The width SUMO has for the ego now, m (see [`TrafficScene::step`]).
    pub fn ego_width_in_sumo_m(&self) -> f64 {
        self.ego_width_m
    }

    /// Places the ego in SUMO. On its route's edges, as the lane-aligned box that covers it
    /// ([`lane_aligned_box`]): SUMO's sublane model keeps every vehicle as a box along its
    /// lane, so an ego at an angle to its lane (mid lane change, at the kink of a polygonal
    /// roundabout) would otherwise reach with its corners into the next lane where SUMO has
    /// nothing, and SUMO's vehicles there would drive into it. The box is at most twice the
    /// ego's width; SUMO has it as wide, its front where the box's front is, at the lane's
    /// heading. Inside junctions and off its route, the ego's own box and pose.
    ///
    /// Either goes onto the nearest lane ([`XyMapping::NearestLane`]); exactly where it is,
    /// off the network, only when no lane is within the match radius (a policy that left the
    /// road). Placed exactly instead (keepRoute 2), an ego that cuts a corner across a junction
    /// at an angle to every lane there is on no lane, and SUMO's sublane model can crash in
    /// the next step (docs/traffic.md has the cases).
    fn move_ego(&mut self, pose: Pose2, speed_mps: f64) -> Result<()> {
        let on_route = self.on_route_index(pose);
        let (length_m, width_m) = (self.ego.length_m, self.ego.width_m);
        let (placed, box_width_m) = match self.lane_yaw_rad(pose, on_route) {
            Some(lane_yaw_rad) => {
                let b = lane_aligned_box(pose, length_m, width_m, lane_yaw_rad);
                (
                    sumo_front_pose(b.pose, b.length_m),
                    b.width_m.min(EGO_BOX_MAX_WIDTHS * width_m),
                )
            }
            None => (sumo_front_pose(pose, length_m), width_m),
        };
        if (box_width_m - self.ego_width_m).abs() > EGO_WIDTH_RESIZE_M {
            self.sumo.set_vehicle_type_width(EGO_TYPE_ID, box_width_m)?;
            self.ego_width_m = box_width_m;
        }
        let (front, angle_deg) = placed;
        let front = crate::sumo::XY {
            x: front.x,
            y: front.y,
        };
        let mut place = |mapping| {
            self.sumo.move_to_xy(
                EGO_ID,
                ("", 0),
                front,
                angle_deg,
                EGO_LANE_MATCH_RADIUS_M,
                mapping,
            )
        };
        match place(XyMapping::NearestLane) {
            // No lane within the radius.
            Err(TrafficError::Sumo { .. }) => place(XyMapping::Anywhere)?,
            placed => placed?,
        }
        self.sumo.set_speed(EGO_ID, speed_mps.max(0.0))
    }

    /// SUMO never teleports (`--time-to-teleport -1`, collisions only warn), so a lost ego is
    /// one that SUMO removed.
    fn check_ego(&mut self) -> Result<()> {
        match self.sumo.vehicle_front(EGO_ID) {
            Ok(_) => Ok(()),
            Err(TrafficError::UnknownVehicle(_)) => {
                Err(TrafficError::EgoLost("SUMO removed it".into()))
            }
            Err(e) => Err(e),
        }
    }

    /// Advances one step with the ego placed at `ego` (from our dynamics) moving at `speed_mps`.
    pub fn step(&mut self, ego: Pose2, speed_mps: f64) -> Result<()> {
        self.step_timed(ego, speed_mps).map(|_| ())
    }

    /// [`TrafficScene::step`], returning the seconds spent inside SUMO's own step (for the
    /// benchmarks' split of SUMO's cost from ours).
    pub fn step_timed(&mut self, ego: Pose2, speed_mps: f64) -> Result<f64> {
        self.move_ego(ego, speed_mps)?;
        let near = self.nearby_vehicles(ego.position, crate::yielding::YIELD_RADIUS_M)?;
        let body = mvdata_sim::boxes::OrientedBox::new(ego, self.ego.length_m, self.ego.width_m);
        let removed = self.yielding.update(
            &mut self.sumo,
            &body,
            speed_mps,
            &near,
            self.ego_waits_for.as_deref(),
            mvdata_sim::STEP_LENGTH_S,
        )?;
        self.jams.count_removed_vehicles(removed);
        let started = std::time::Instant::now();
        self.sumo.step()?;
        let in_step_s = started.elapsed().as_secs_f64();
        self.steps += 1;
        self.check_ego()?;
        if let Some(progress) = self.progress {
            let now = EgoNow {
                time_s: self.steps as f64 * mvdata_sim::STEP_LENGTH_S,
                pose: ego,
                speed_mps,
                front_s_m: progress.s_m + self.ego.length_m / 2.0,
                route_index: progress.index,
                length_m: self.ego.length_m,
                width_m: self.ego.width_m,
            };
            let world = crate::scenarios::World {
                map: &self.road_map,
                route: &self.route,
                parked: &self.parked_cars,
            };
            self.scenarios
                .step(&mut self.sumo, world, now, self.steps)?;
        }
        if self.steps.is_multiple_of(BACKGROUND_UPKEEP_STEPS) {
            self.jams.clear(
                &mut self.sumo,
                BACKGROUND_UPKEEP_STEPS as f64 * mvdata_sim::STEP_LENGTH_S,
                self.ego_waits_for.as_deref(),
            )?;
            self.keep_fleets(ego.position)?;
        }
        Ok(in_step_s)
    }

    /// Tops the background vehicles and pedestrians up to their fleets' sizes around `at`
    /// (every [`BACKGROUND_UPKEEP_STEPS`] steps of an episode, and of the bare step).
    fn keep_fleets(&mut self, at: Vec2) -> Result<()> {
        self.background.maintain(&mut self.sumo, at)?;
        self.pedestrians.maintain(&mut self.sumo, at)
    }

    /// Simulation time, s.
    pub fn time_s(&mut self) -> Result<f64> {
        self.sumo.time_s()
    }

    /// The ego as SUMO has it (box-centre pose).
    pub fn ego_in_sumo(&mut self) -> Result<Pose2> {
        let r = self.sumo.vehicle(EGO_ID)?;
        Ok(center_pose_from_sumo(
            Vec2::new(r.front_x, r.front_y),
            r.angle_deg,
            r.length_m,
        ))
    }

    /// Background vehicles that exist (driving or waiting for insertion).
    pub fn background_alive(&self) -> usize {
        self.background.alive()
    }

    /// Tells the scene which road user the ego's driver waits for now (the expert's plan
    /// names it; `None` for none): a background vehicle that waits for the ego while the ego
    /// waits for it is in a ring the jam clearing may break ([`crate::jams`]).
    pub fn set_ego_waits_for(&mut self, id: Option<&str>) {
        if self.ego_waits_for.as_deref() != id {
            self.ego_waits_for = id.map(str::to_string);
        }
    }

    /// The background fleets this net took.
    pub fn fleet(&self) -> Fleet {
        self.fleet
    }

    /// Background vehicles and people removed so far from jams ([`crate::jams`]).
    pub fn jams_cleared(&self) -> JamsCleared {
        self.jams.cleared()
    }

    /// Background vehicles added since the start (more than the target once some finished
    /// and were replaced).
    pub fn background_spawned(&self) -> u64 {
        self.background.spawned()
    }

    /// Background vehicles driving on the network now.
    pub fn background_driving(&mut self) -> Result<usize> {
        Ok(self.sumo.vehicle_count()?.saturating_sub(1))
    }

    /// Every other road user (SUMO's vehicles, the parked cars, SUMO's pedestrians, a
    /// scenario's pedestrian) whose centre lies within `radius_m` of `center`, each kind
    /// sorted by id.
    pub fn nearby_actors(&mut self, center: Vec2, radius_m: f64) -> Result<Vec<NearbyActor>> {
        let mut out = self.nearby_vehicles(center, radius_m)?;
        out.extend(
            self.parked_cars
                .iter()
                .filter(|p| p.pose.position.distance(center) <= radius_m)
                .cloned(),
        );
        out.extend(self.nearby_pedestrians(center, radius_m)?);
        out.extend(self.scenarios.actors(center, radius_m));
        Ok(out)
    }

    /// The scenario events that started since the last call.
    pub fn take_scenario_events(&mut self) -> Vec<ScenarioEvent> {
        self.scenarios.take_events()
    }

    /// Every pedestrian within `radius_m` of `center`, sorted by id (SUMO's person position is
    /// its front, as a vehicle's).
    pub fn nearby_pedestrians(&mut self, center: Vec2, radius_m: f64) -> Result<Vec<NearbyActor>> {
        let mut out: Vec<NearbyActor> = self
            .sumo
            .persons_near(center.x, center.y, radius_m)?
            .into_iter()
            .filter_map(|r| {
                let pose =
                    center_pose_from_sumo(Vec2::new(r.front_x, r.front_y), r.angle_deg, r.length_m);
                (pose.position.distance(center) <= radius_m).then_some(NearbyActor {
                    kind: ActorKind::Pedestrian,
                    type_id: r.type_id,
                    lane_id: r.lane_id,
                    pose,
                    speed_mps: r.speed_mps,
                    accel_mps2: 0.0,
                    length_m: r.length_m,
                    width_m: r.width_m,
                    height_m: r.height_m,
                    braking: false,
                    blinker_left: false,
                    blinker_right: false,
                    id: r.id,
                })
            })
            .filter(|a| a.id.starts_with(PEDESTRIAN_PREFIX))
            .collect();
        out.sort_by(|a, b| a.id.cmp(&b.id));
        Ok(out)
    }

    /// Every other vehicle whose centre lies within `radius_m` of `center`, sorted by id.
    pub fn nearby_vehicles(&mut self, center: Vec2, radius_m: f64) -> Result<Vec<NearbyActor>> {
        let mut out: Vec<NearbyActor> = self
            .sumo
            .vehicles_near(center.x, center.y, radius_m)?
            .into_iter()
            .filter(|r| r.id != EGO_ID)
            .filter_map(|r| {
                let pose =
                    center_pose_from_sumo(Vec2::new(r.front_x, r.front_y), r.angle_deg, r.length_m);
                (pose.position.distance(center) <= radius_m).then(|| NearbyActor {
                    kind: ActorKind::Vehicle,
                    type_id: r.type_id.trim_start_matches(BACKGROUND_PREFIX).to_owned(),
                    id: r.id,
                    lane_id: r.lane_id,
                    pose,
                    speed_mps: r.speed_mps,
                    accel_mps2: r.accel_mps2,
                    length_m: r.length_m,
                    width_m: r.width_m,
                    height_m: r.height_m,
                    braking: r.signals & SIGNAL_BRAKELIGHT != 0,
                    blinker_left: r.signals & SIGNAL_BLINKER_LEFT != 0,
                    blinker_right: r.signals & SIGNAL_BLINKER_RIGHT != 0,
                })
            })
            .collect();
        out.sort_by(|a, b| a.id.cmp(&b.id));
        Ok(out)
    }

    /// The state string of every traffic light, by id.
    pub fn traffic_light_states(&mut self) -> Result<BTreeMap<String, String>> {
        let ids = self.road_map.traffic_lights.clone();
        ids.into_iter()
            .map(|id| {
                let state = self.sumo.traffic_light_state(&id)?;
                Ok((id, state))
            })
            .collect()
    }

    /// What each signal on the ego route shows now, in route order (reads only the lights
    /// the route passes).
    pub fn route_signal_states(&mut self) -> Result<Vec<RouteSignalState>> {
        let mut states: BTreeMap<&str, String> = BTreeMap::new();
        let mut out = Vec::with_capacity(self.route.signals.len());
        for s in &self.route.signals {
            let tls = s.signal.tls_id.as_str();
            if !states.contains_key(tls) {
                states.insert(tls, self.sumo.traffic_light_state(tls)?);
            }
            out.push(RouteSignalState {
                signal: s.signal.clone(),
                stop_s_m: s.stop_s_m,
                state: states[tls]
                    .chars()
                    .nth(s.signal.link_index)
                    .map_or(LightState::Off, LightState::from_sumo),
            });
        }
        Ok(out)
    }

    /// Parks a vehicle of a catalogue type on a lane at a position (it never moves): a
    /// static obstacle for tests and scenarios. Returns its id.
    pub fn add_parked_vehicle(
        &mut self,
        lane_id: &str,
        position_m: f64,
        type_id: &str,
    ) -> Result<String> {
        let lane = self
            .road_map
            .lane(lane_id)
            .ok_or_else(|| TrafficError::NoRoute(format!("no lane {lane_id} to park on")))?;
        let (edge, index) = (lane.edge_id.clone(), lane.index.to_string());
        self.parked += 1;
        let id = format!("parked.{}", self.parked);
        let route = format!("{id}.route");
        self.sumo.add_route(&route, &[edge])?;
        self.sumo.add_vehicle(&NewVehicle {
            id: &id,
            route: &route,
            vtype: &format!("{BACKGROUND_PREFIX}{type_id}"),
            depart_lane: &index,
            depart_pos: &format!("{position_m}"),
            depart_speed: "0",
        })?;
        self.sumo.make_externally_driven(&id)?;
        self.sumo.set_speed(&id, 0.0)?;
        Ok(id)
    }

    /// Sets every light to the same signal character (e.g. 'r'), for scripted scenarios.
    pub fn force_all_lights(&mut self, signal: char) -> Result<()> {
        for id in self.road_map.traffic_lights.clone() {
            let len = self.sumo.traffic_light_state(&id)?.chars().count();
            self.sumo
                .set_traffic_light_state(&id, &signal.to_string().repeat(len))?;
        }
        Ok(())
    }

    /// SUMO's own step and nothing of ours around it (the ego not moved, nobody held, no
    /// scenario, no jam cleared), with the background fleets kept at their size as an episode
    /// keeps them (outside the time measured): the benchmarks' bare SUMO step with the
    /// configured number of vehicles. Stepped alone, SUMO's fleet shrinks as trips end (150
    /// vehicles to 53 over 2000 steps in the benchmark scene), and so does its step's cost.
    /// Returns the seconds inside SUMO's step.
    pub fn bare_step(&mut self) -> Result<f64> {
        let started = std::time::Instant::now();
        self.sumo.step()?;
        let in_step_s = started.elapsed().as_secs_f64();
        self.steps += 1;
        if self.steps.is_multiple_of(BACKGROUND_UPKEEP_STEPS) {
            self.keep_fleets(self.start_pose().position)?;
        }
        Ok(in_step_s)
    }

    /// Direct access for tests and benchmarks of the raw SUMO cost.
    pub fn sumo(&mut self) -> &mut Sumo {
        &mut self.sumo
    }

    /// Closes SUMO, reporting a failure to close.
    pub fn close(self) -> Result<()> {
        self.sumo.close()
    }
}
