//! Scenario events in the spirit of the CARLA leaderboard's: seeded, at a chosen rate, each
//! made of the episode's own traffic and recorded as a `ScenarioEvent`.
//!
//! - Hard braking ahead: the ego's leader, 8-30 m ahead in its lane, brakes to a stop at about
//!   7 m/s^2, stands 2 s and drives on.
//! - Cut-in: a vehicle in the lane beside the ego's, 2-25 m ahead of its front, changes into the
//!   ego's lane within 2 s.
//! - Red-light runner: while the ego approaches a green light, a vehicle coming to the same
//!   junction on red drives through it.
//! - A pedestrian steps out: from the kerb 3 s ahead of the ego (at least 15 m; from a gap
//!   between the parked cars where the street has a parking lane), a pedestrian
//!   walks across the ego's side of the road to just over the centre line, waits there until
//!   the ego has passed (20 s at most), and walks back to the kerb (round the ego, if it stands
//!   in the way). SUMO has no such person (its people keep to walkable lanes): it is the
//!   scene's own, and the vehicles SUMO drives do not see it; it keeps out of the middle of
//!   their lanes.
//!
//! After each event (and at the start) the scenarios wait a seeded pause: 5 s and an
//! exponential time with a mean of `60 / rate_per_min` s. Then the next kind in a seeded
//! rotation has 10 s to itself: it starts as soon as its conditions hold; after that, every
//! half second, the kinds are tried from it on, and the first whose conditions hold starts
//! (the rotation goes on after it).

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::sumo::{Sumo, VehicleReadout};
use mvdata_sim::geometry::{Vec2, wrap_angle};
use mvdata_sim::pose::{Pose2, center_pose_from_sumo};
use mvdata_sim::road_map::RoadMap;
use mvdata_sim::route::EgoRoute;
use mvdata_sim::route_tracker::project;
use mvdata_sim::scene::{ActorKind, NearbyActor, ScenarioEvent, ScenarioKind};

/// How often scenarios happen.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ScenarioSettings {
    /// Mean events per minute of driving (0: none).
    pub rate_per_min: f64,
}

impl Default for ScenarioSettings {
    fn default() -> Self {
        ScenarioSettings { rate_per_min: 2.0 }
    }
}

/// Events are at least this far apart, and none comes in the first this many seconds, s.
const MIN_PAUSE_S: f64 = 5.0;
/// The next kind in the rotation has this long to itself, s.
const OWN_TURN_S: f64 = 10.0;
/// Triggers are looked for every this many steps (0.5 s).
const CHECK_EVERY_STEPS: u64 = 10;
/// Vehicles within this of the ego are candidates, m.
const CANDIDATE_RADIUS_M: f64 = 80.0;
/// SUMO speed modes (TraCI): all checks; and regard safe speed and the acceleration limits but
/// neither right of way nor red lights (a red-light runner).
const SPEED_MODE_DEFAULT: i32 = 31;
const SPEED_MODE_RUN_RED: i32 = 7;
/// ... and all checks but its deceleration limit (a hard braker's: SUMO's cars brake at 4.5
/// m/s^2 at most otherwise).
const SPEED_MODE_BRAKE_HARD: i32 = 27;
/// SUMO's default lane-change mode, and none of its own changes (a cut-in's).
const LANE_CHANGE_MODE_DEFAULT: i32 = 1621;
const LANE_CHANGE_MODE_NONE: i32 = 0;
/// How long a cut-in's change takes, s, and when its own lane changes come back, s.
const CUT_IN_DURATION_S: f64 = 2.0;
const CUT_IN_RESTORE_S: f64 = 6.0;
/// Hard braking: about this deceleration, m/s^2, then standing this long, s.
const HARD_BRAKE_MPS2: f64 = 7.0;
const HARD_BRAKE_STAND_S: f64 = 2.0;
/// A red-light runner is given back its right-of-way checks after this, s.
const RED_RUNNER_RESTORE_S: f64 = 12.0;
/// The stepping-out pedestrian: walking speed, m/s, SUMO's default size, how far ahead in
/// time of the ego's front it steps out (at least this far, m).
const WALKER_MPS: f64 = 1.4;
const WALKER_SIZE_M: (f64, f64, f64) = (0.215, 0.478, 1.72);
const WALKER_LEAD_S: f64 = 3.0;
const WALKER_MIN_AHEAD_M: f64 = 15.0;
/// It waits this far beyond the centre line, m (clear of a vehicle in the ego's lanes, half
/// a lane from the oncoming ones' centre), until the ego is this far past, m, or at most this
/// long, s.
const WALKER_BEYOND_CENTRE_M: f64 = 0.5;
const WALKER_PASSED_M: f64 = 6.0;
const WALKER_WAIT_S: f64 = 20.0;
/// On its way back it keeps this far from the ego's body, m.
const WALKER_BERTH_M: f64 = 0.5;

/// What the scenarios are made in: the road map, the ego's route, the parked cars.
#[derive(Debug, Clone, Copy)]
pub struct World<'a> {
    pub map: &'a RoadMap,
    pub route: &'a EgoRoute,
    pub parked: &'a [NearbyActor],
}

/// What the ego is doing now, for the triggers.
#[derive(Debug, Clone, Copy)]
pub struct EgoNow {
    pub time_s: f64,
    pub pose: Pose2,
    pub speed_mps: f64,
    /// Arc length of its front along the route, m, and the index of its route point.
    pub front_s_m: f64,
    pub route_index: usize,
    pub length_m: f64,
    pub width_m: f64,
}

/// An event in progress that must be undone later.
#[derive(Debug, Clone)]
enum Undo {
    /// Release the hard braker once it has stood (`stopped_since_s`).
    Braking {
        id: String,
        stopped_since_s: Option<f64>,
    },
    LaneChangeMode {
        id: String,
        at_s: f64,
    },
    SpeedMode {
        id: String,
        at_s: f64,
    },
}

/// The stepping-out pedestrian's state.
#[derive(Debug, Clone)]
struct Walker {
    id: String,
    kerb: Vec2,
    /// The farthest point it walks to, and the direction from the kerb to it.
    turn: Vec2,
    across: Vec2,
    position: Vec2,
    /// Where along the route it crosses, m.
    s_m: f64,
    /// When it reached the centre line, s.
    waited_from_s: Option<f64>,
    returning: bool,
    speed_mps: f64,
    /// The way it last walked (unit).
    facing: Vec2,
}

impl Walker {
    /// Where it walks next on its way back: straight across to the kerb level with it, unless
    /// the ego's body (with `WALKER_BERTH_M` round it) is in the way, as when the ego has
    /// stopped beside it; then along the road first, to go round the nearer end of the ego.
    /// (It walked straight back into a Microlino that stood waiting for it: SUMO's kuehne.)
    fn way_back(&self, ego: &EgoNow) -> Vec2 {
        let forward = Vec2::new(self.across.y, -self.across.x);
        let kerb_here = self.kerb + forward * (self.position - self.kerb).dot(forward);
        let ego_forward = Vec2::from_heading(ego.pose.yaw_rad);
        let ego_left = Vec2::new(-ego_forward.y, ego_forward.x);
        let in_the_way = |p: Vec2| {
            let rel = p - ego.pose.position;
            rel.dot(ego_forward).abs() <= ego.length_m / 2.0 + WALKER_BERTH_M
                && rel.dot(ego_left).abs() <= ego.width_m / 2.0 + WALKER_BERTH_M
        };
        let blocked = (0..=20).any(|k| in_the_way(self.position.lerp(kerb_here, k as f64 / 20.0)));
        if !blocked {
            kerb_here
        } else if (self.position - ego.pose.position).dot(forward) >= 0.0 {
            self.position + forward
        } else {
            self.position - forward
        }
    }
}

/// The scenarios of an episode.
#[derive(Debug)]
pub struct Scenarios {
    settings: ScenarioSettings,
    rng: ChaCha8Rng,
    order: Vec<ScenarioKind>,
    next_kind: usize,
    /// No new event before this, s.
    idle_until_s: f64,
    undo: Vec<Undo>,
    walker: Option<Walker>,
    walkers: u64,
    events: Vec<ScenarioEvent>,
}

impl Scenarios {
    pub fn new(settings: ScenarioSettings, seed: u64) -> Scenarios {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7363_656e_6172_696f);
        let mut order = ScenarioKind::ALL.to_vec();
        order.shuffle(&mut rng);
        let mut s = Scenarios {
            settings,
            rng,
            order,
            next_kind: 0,
            idle_until_s: 0.0,
            undo: Vec::new(),
            walker: None,
            walkers: 0,
            events: Vec::new(),
        };
        s.pause(0.0);
        s
    }

    /// The seeded pause after an event at `time_s`.
    fn pause(&mut self, time_s: f64) {
        let rate = self.settings.rate_per_min;
        let mean_s = if rate > 0.0 {
            60.0 / rate
        } else {
            f64::INFINITY
        };
        let u: f64 = self.rng.random_range(f64::EPSILON..1.0);
        self.idle_until_s = time_s + MIN_PAUSE_S - mean_s * u.ln();
    }

    /// The events since the last call.
    pub fn take_events(&mut self) -> Vec<ScenarioEvent> {
        std::mem::take(&mut self.events)
    }

    /// The scene's own road users (the stepping-out pedestrian), within `radius_m` of `centre`.
    pub fn actors(&self, centre: Vec2, radius_m: f64) -> Vec<NearbyActor> {
        let Some(w) = &self.walker else {
            return Vec::new();
        };
        if w.position.distance(centre) > radius_m {
            return Vec::new();
        }
        let heading = w.facing;
        vec![NearbyActor {
            kind: ActorKind::Pedestrian,
            id: w.id.clone(),
            type_id: "scenario.pedestrian".into(),
            lane_id: String::new(),
            pose: Pose2 {
                position: w.position,
                yaw_rad: heading.heading(),
            },
            speed_mps: w.speed_mps,
            accel_mps2: 0.0,
            length_m: WALKER_SIZE_M.0,
            width_m: WALKER_SIZE_M.1,
            height_m: WALKER_SIZE_M.2,
            braking: false,
            blinker_left: false,
            blinker_right: false,
        }]
    }

    /// One step: moves the pedestrian, undoes what is due, and every half second looks for
    /// the current kind's trigger.
    pub fn step(
        &mut self,
        sumo: &mut Sumo,
        world: World<'_>,
        ego: EgoNow,
        step: u64,
    ) -> Result<()> {
        let (map, route) = (world.map, world.route);
        self.walk(ego);
        self.undo_due(sumo, ego.time_s)?;
        if self.settings.rate_per_min <= 0.0
            || !step.is_multiple_of(CHECK_EVERY_STEPS)
            || ego.time_s < self.idle_until_s
            || self.walker.is_some()
        {
            return Ok(());
        }
        let own_turn = ego.time_s < self.idle_until_s + OWN_TURN_S;
        let kinds = if own_turn { 1 } else { self.order.len() };
        for k in 0..kinds {
            let turn = (self.next_kind + k) % self.order.len();
            let kind = self.order[turn];
            let started = match kind {
                ScenarioKind::HardBraking => self.hard_braking(sumo, route, ego)?,
                ScenarioKind::CutIn => self.cut_in(sumo, map, route, ego)?,
                ScenarioKind::RedLightRunner => self.red_light_runner(sumo, map, route, ego)?,
                ScenarioKind::PedestrianSteppingOut => self.step_out(world, ego),
            };
            if let Some((actor_id, position)) = started {
                self.events.push(ScenarioEvent {
                    time_s: ego.time_s,
                    kind,
                    actor_id,
                    position,
                });
                self.next_kind = (turn + 1) % self.order.len();
                self.pause(ego.time_s);
                break;
            }
        }
        Ok(())
    }

    fn undo_due(&mut self, sumo: &mut Sumo, time_s: f64) -> Result<()> {
        let mut keep = Vec::new();
        for undo in std::mem::take(&mut self.undo) {
            let done = match &undo {
                Undo::Braking {
                    id,
                    stopped_since_s,
                } => match (sumo.vehicle(id), stopped_since_s) {
                    (Err(_), _) => true,
                    // Stood long enough: it drives on as SUMO drives it.
                    (Ok(_), Some(t)) if time_s - *t >= HARD_BRAKE_STAND_S => {
                        sumo.set_speed(id, -1.0)?;
                        sumo.set_speed_mode(id, SPEED_MODE_DEFAULT)?;
                        true
                    }
                    (Ok(_), Some(_)) => false,
                    // Stopped: held there.
                    (Ok(r), None) if r.speed_mps < 0.1 => {
                        sumo.set_speed(id, 0.0)?;
                        keep.push(Undo::Braking {
                            id: id.clone(),
                            stopped_since_s: Some(time_s),
                        });
                        continue;
                    }
                    (Ok(_), None) => false,
                },
                // (A vehicle gone by then needs nothing: the error is dropped.)
                Undo::LaneChangeMode { id, at_s } => {
                    time_s >= *at_s && {
                        let _ = sumo.set_lane_change_mode(id, LANE_CHANGE_MODE_DEFAULT);
                        true
                    }
                }
                Undo::SpeedMode { id, at_s } => {
                    time_s >= *at_s && {
                        let _ = sumo.set_speed_mode(id, SPEED_MODE_DEFAULT);
                        true
                    }
                }
            };
            if !done {
                keep.push(undo);
            }
        }
        self.undo = keep;
        Ok(())
    }

    /// The vehicles near the ego in our conventions, with SUMO's readout.
    fn candidates(sumo: &mut Sumo, ego: EgoNow) -> Result<Vec<(VehicleReadout, Pose2)>> {
        Ok(sumo
            .vehicles_near(ego.pose.position.x, ego.pose.position.y, CANDIDATE_RADIUS_M)?
            .into_iter()
            .filter(|r| r.id.starts_with(crate::background::BACKGROUND_PREFIX))
            .map(|r| {
                let pose =
                    center_pose_from_sumo(Vec2::new(r.front_x, r.front_y), r.angle_deg, r.length_m);
                (r, pose)
            })
            .collect())
    }

    /// The nearest vehicle ahead in the ego's lane, 8-30 m from its front, moving.
    fn hard_braking(
        &mut self,
        sumo: &mut Sumo,
        route: &EgoRoute,
        ego: EgoNow,
    ) -> Result<Option<(String, Vec2)>> {
        let lane = &route.points[ego.route_index].lane_id;
        let mut best: Option<(f64, VehicleReadout, Pose2)> = None;
        for (r, pose) in Self::candidates(sumo, ego)? {
            if &r.lane_id != lane || r.speed_mps < 4.0 {
                continue;
            }
            let along = project(route, pose.position, ego.route_index, 0.0, 60.0);
            let gap = along.s_m - r.length_m / 2.0 - ego.front_s_m;
            if (8.0..=30.0).contains(&gap) && best.as_ref().is_none_or(|(g, ..)| gap < *g) {
                best = Some((gap, r, pose));
            }
        }
        let Some((_, r, pose)) = best else {
            return Ok(None);
        };
        sumo.set_speed_mode(&r.id, SPEED_MODE_BRAKE_HARD)?;
        sumo.slow_down(&r.id, 0.0, (r.speed_mps / HARD_BRAKE_MPS2).max(0.5))?;
        self.undo.push(Undo::Braking {
            id: r.id.clone(),
            stopped_since_s: None,
        });
        Ok(Some((r.id, pose.position)))
    }

    /// A vehicle in a lane beside the ego's (same edge), 2-25 m ahead of its front.
    fn cut_in(
        &mut self,
        sumo: &mut Sumo,
        map: &RoadMap,
        route: &EgoRoute,
        ego: EgoNow,
    ) -> Result<Option<(String, Vec2)>> {
        let point = &route.points[ego.route_index];
        let Some(ego_lane) = map.lane(&point.lane_id).filter(|_| !point.in_junction) else {
            return Ok(None);
        };
        for (r, pose) in Self::candidates(sumo, ego)? {
            let Some(lane) = map.lane(&r.lane_id) else {
                continue;
            };
            if lane.edge_id != ego_lane.edge_id
                || lane.index.abs_diff(ego_lane.index) != 1
                || r.speed_mps < 3.0
                || wrap_angle(pose.yaw_rad - ego.pose.yaw_rad).abs() > 0.3
            {
                continue;
            }
            let rel = pose.position - ego.pose.position;
            let forward = Vec2::from_heading(ego.pose.yaw_rad);
            let ahead =
                rel.x * forward.x + rel.y * forward.y - ego.length_m / 2.0 - r.length_m / 2.0;
            if !(2.0..=25.0).contains(&ahead) {
                continue;
            }
            sumo.set_lane_change_mode(&r.id, LANE_CHANGE_MODE_NONE)?;
            sumo.change_lane(&r.id, ego_lane.index, CUT_IN_DURATION_S)?;
            self.undo.push(Undo::LaneChangeMode {
                id: r.id.clone(),
                at_s: ego.time_s + CUT_IN_RESTORE_S,
            });
            return Ok(Some((r.id, pose.position)));
        }
        Ok(None)
    }

    /// While the ego's next light, 10-60 m ahead, is green: a vehicle 10-80 m before a stop
    /// line of the same light that shows red, moving at 3 m/s or more, runs it.
    fn red_light_runner(
        &mut self,
        sumo: &mut Sumo,
        map: &RoadMap,
        route: &EgoRoute,
        ego: EgoNow,
    ) -> Result<Option<(String, Vec2)>> {
        let Some(next) = route
            .signals
            .iter()
            .find(|s| s.stop_s_m > ego.front_s_m)
            .filter(|s| (10.0..=60.0).contains(&(s.stop_s_m - ego.front_s_m)))
        else {
            return Ok(None);
        };
        let tls = &next.signal.tls_id;
        let state: Vec<char> = sumo.traffic_light_state(tls)?.chars().collect();
        let shows = |i: usize| state.get(i).copied().unwrap_or('o');
        if !matches!(shows(next.signal.link_index), 'g' | 'G') {
            return Ok(None);
        }
        for (r, pose) in Self::candidates(sumo, ego)? {
            if r.speed_mps < 3.0 || r.lane_id == next.from_lane {
                continue;
            }
            let Some(stop) = map.stop_lines.iter().find(|l| l.lane_id == r.lane_id) else {
                continue;
            };
            if !stop
                .signals
                .iter()
                .any(|s| &s.tls_id == tls && matches!(shows(s.link_index), 'r'))
            {
                continue;
            }
            let to_stop = pose.position.distance(stop.left.lerp(stop.right, 0.5));
            if !(10.0..=80.0).contains(&to_stop) {
                continue;
            }
            sumo.set_speed_mode(&r.id, SPEED_MODE_RUN_RED)?;
            self.undo.push(Undo::SpeedMode {
                id: r.id.clone(),
                at_s: ego.time_s + RED_RUNNER_RESTORE_S,
            });
            return Ok(Some((r.id, pose.position)));
        }
        Ok(None)
    }

    /// A pedestrian at the kerb 3 s (at least 15 m) ahead of the ego's front, on a stretch of
    /// road with no junction within 10 m.
    fn step_out(&mut self, world: World<'_>, ego: EgoNow) -> Option<(String, Vec2)> {
        let (map, route) = (world.map, world.route);
        let s_m = ego.front_s_m + (WALKER_LEAD_S * ego.speed_mps).max(WALKER_MIN_AHEAD_M);
        let i = route.points.partition_point(|p| p.s_m < s_m);
        let window = route
            .points
            .get(i.saturating_sub(10)..(i + 10).min(route.points.len()))?;
        if window.len() < 20 || window.iter().any(|p| p.in_junction) {
            return None;
        }
        let point = &route.points[i];
        let lane = map.lane(&point.lane_id)?;
        // The carriageway lanes of the ego's edge: the kerb is right of the lowest-index one,
        // the centre line left of the highest.
        let lanes: Vec<_> = map
            .lanes
            .iter()
            .filter(|l| l.edge_id == lane.edge_id && l.kind().is_carriageway())
            .collect();
        let left = Vec2::from_heading(point.yaw_rad + std::f64::consts::FRAC_PI_2);
        let offset_of = |l: &mvdata_sim::road_map::Lane| {
            mvdata_sim::geometry::signed_offset_from_polyline(&l.shape, point.position)
                .unwrap_or(0.0)
        };
        // Each lane's centre relative to the route point, across the road (left positive).
        let mut right_edge = f64::MAX;
        let mut left_edge = f64::MIN;
        for l in &lanes {
            let centre = -offset_of(l);
            right_edge = right_edge.min(centre - l.width_m / 2.0);
            left_edge = left_edge.max(centre + l.width_m / 2.0);
        }
        if lanes.is_empty() {
            return None;
        }
        // From the parking lane beside the kerb where the town has one (right of the
        // carriageway), in a gap between its parked cars: the first of the places a metre
        // apart along the road, from here on, that no car is within 0.8 m of.
        let forward = Vec2::from_heading(point.yaw_rad);
        let kerb = (0..8)
            .map(|k| point.position + left * (right_edge - 0.5) + forward * k as f64)
            .find(|p| {
                world.parked.iter().all(|car| {
                    let rel = *p - car.pose.position;
                    let f = Vec2::from_heading(car.pose.yaw_rad);
                    let along = rel.x * f.x + rel.y * f.y;
                    let across = -rel.x * f.y + rel.y * f.x;
                    along.abs() > car.length_m / 2.0 + 0.8 || across.abs() > car.width_m / 2.0 + 0.8
                })
            })?;
        let turn = point.position + left * (left_edge + WALKER_BEYOND_CENTRE_M);
        let id = format!("scenario.ped.{}", self.walkers);
        self.walkers += 1;
        self.walker = Some(Walker {
            id: id.clone(),
            kerb,
            turn,
            across: left,
            position: kerb,
            s_m,
            waited_from_s: None,
            returning: false,
            speed_mps: WALKER_MPS,
            facing: left,
        });
        Some((id, kerb))
    }

    /// Moves the pedestrian: out over the centre line, a wait there until the ego has passed,
    /// back to the kerb; gone once there.
    fn walk(&mut self, ego: EgoNow) {
        let Some(w) = &mut self.walker else {
            return;
        };
        let passed = ego.front_s_m - ego.length_m > w.s_m + WALKER_PASSED_M;
        if w.waited_from_s
            .is_some_and(|t| passed || ego.time_s - t >= WALKER_WAIT_S)
        {
            w.returning = true;
        }
        let target = if w.returning {
            w.way_back(&ego)
        } else {
            w.turn
        };
        let to = target - w.position;
        let d = to.norm();
        let step_m = WALKER_MPS * mvdata_sim::STEP_LENGTH_S;
        if d <= step_m {
            w.position = target;
            w.speed_mps = 0.0;
            if w.returning {
                self.walker = None;
            } else if w.waited_from_s.is_none() {
                w.waited_from_s = Some(ego.time_s);
            }
        } else {
            w.position = w.position + to * (step_m / d);
            w.speed_mps = WALKER_MPS;
            w.facing = to * (1.0 / d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The walker, waiting over the centre line (y = 1.6) with its kerb at y = -2.5, turns back
    /// beside a Microlino (2.4 m x 1.5 m) standing at the origin heading +x: it goes round the
    /// ego, never within its berth, and reaches the kerb. Straight back it walked through it.
    #[test]
    fn the_returning_walker_goes_round_an_ego_that_stands_beside_it() {
        for walker_x in [0.9, -0.6] {
            let mut scenarios = Scenarios::new(ScenarioSettings::default(), 0);
            let across = Vec2::new(0.0, 1.0);
            scenarios.walker = Some(Walker {
                id: "scenario.ped.0".into(),
                kerb: Vec2::new(walker_x, -2.5),
                turn: Vec2::new(walker_x, 1.6),
                across,
                position: Vec2::new(walker_x, 1.6),
                s_m: 1000.0,
                waited_from_s: Some(0.0),
                returning: true,
                speed_mps: 0.0,
                facing: across,
            });
            let ego = EgoNow {
                time_s: 30.0,
                pose: Pose2 {
                    position: Vec2::new(0.0, 0.0),
                    yaw_rad: 0.0,
                },
                speed_mps: 0.0,
                front_s_m: 10.0,
                route_index: 0,
                length_m: 2.4,
                width_m: 1.5,
            };
            let mut last = Vec2::default();
            for _ in 0..(30.0 / mvdata_sim::STEP_LENGTH_S) as usize {
                let Some(w) = &scenarios.walker else {
                    break;
                };
                last = w.position;
                let clear = last.x.abs() > 1.2 + 0.45 || last.y.abs() > 0.75 + 0.45;
                assert!(
                    clear,
                    "from x {walker_x}: at {last:?}, inside the ego's berth"
                );
                scenarios.walk(ego);
            }
            assert!(
                scenarios.walker.is_none(),
                "from x {walker_x}: still out, at {last:?}"
            );
            assert!(
                (last.y + 2.5).abs() < 0.1,
                "from x {walker_x}: ended at {last:?}"
            );
        }
    }
}
