//! A learned policy as the episode's driver: at each policy step the sensors the policy reads
//! are captured and sent with the privileged observation (the fields of a shard sample), and
//! the answer is turned into controls by TransFuser++'s fixed waypoint controller (or used as
//! given, for policies that output controls). Between policy steps the last answer is held:
//! its waypoints stay where they were in the world and are read in each step's ego frame.

use std::time::Duration;

use mvdata_schemas::privileged::PrivilegedFields;
use mvdata_schemas::{Array, PhysicsLayout, VehicleProfile, physics_bounds::Bounds};
use mvdata_sim::Pose2;
use mvdata_sim::geometry::Vec2;
use mvdata_sim::road_map::RoadMap;
use mvdata_sim::route::EgoRoute;

use crate::record::jpeg::JpegEncoder;
use crate::record::messages::{self as m, to_ego};
use crate::record::targets::TargetPlanner;
use mvdata_sim::creep::{Creep, CreepState, SafetyBox};
use mvdata_sim::driver::{DriveError, Driver, Observation, Plan, PlanPoint, PolicyStep};
use mvdata_sim::dynamics::Control;
use mvdata_sim::sensors::rig::{Draw, RigConfig, SensorRig};
use mvdata_sim::sensors::world::StaticWorld;
use mvdata_sim::waypoint_controller::WaypointController;

use super::process::{PolicyError, PolicyProcess};
use super::protocol::{Action, ObservationMessage, Reads, action_of};

/// The physics inputs of one vehicle, as a shard sample has them.
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicsInputs {
    pub normalized: Array,
    pub mask: Array,
    pub raw: Array,
}

impl PhysicsInputs {
    /// The vehicle's vector in `layout`, normalised with `bounds`.
    pub fn of(
        profile: &VehicleProfile,
        layout: PhysicsLayout,
        bounds: &Bounds,
    ) -> Result<PhysicsInputs, mvdata_schemas::ProfileError> {
        let v = layout.vector(profile)?;
        let mask: Vec<u32> = v.mask.iter().map(|m| u32::from(*m)).collect();
        let (normalized, _) = bounds.normalize(&v.values, &mask);
        let d = v.values.len() as u32;
        Ok(PhysicsInputs {
            normalized: Array::f32(&[d], normalized),
            mask: Array::u8(&[d], v.mask.clone()),
            raw: Array::f32(&[d], v.values.iter().map(|x| *x as f32)),
        })
    }
}

/// What the driver knows about its episode.
#[derive(Debug, Clone)]
pub struct PolicyEpisode {
    pub profile: VehicleProfile,
    pub episode: String,
    /// The episode's seed (the sensors' world and LiDAR drop-out, as the recorder's).
    pub seed: u64,
    pub physics: PhysicsInputs,
    /// The policy is asked every this many 20 Hz steps.
    pub every_steps: u64,
    pub timeout: Duration,
    /// Restart the vehicle after 55 s of standing, as TransFuser++'s agent does
    /// ([`mvdata_sim::creep`]); applies to waypoint answers (the fixed controller's controls).
    pub creep: bool,
}

/// The policy's last answer, held until the next.
#[derive(Debug, Clone)]
enum Held {
    Waypoints {
        world: Vec<Vec2>,
        target_speed_mps: Option<f64>,
    },
    Control(Control),
}

/// Drives with a policy process.
#[derive(Debug)]
pub struct PolicyDriver<'p> {
    process: &'p mut PolicyProcess,
    episode: PolicyEpisode,
    /// The sensors over the episode's world; none for a policy that reads no sensor.
    rig: Option<SensorRig>,
    jpeg: JpegEncoder,
    targets: TargetPlanner,
    controller: WaypointController,
    held: Option<Held>,
    creep: Creep,
    safety_box: SafetyBox,
    /// Whether the latest LiDAR sweep (or, without the LiDAR, a road user's box) is in the
    /// safety box.
    safety_box_occupied: bool,
    /// The sensors the policy reads.
    reads: Reads,
}

impl<'p> PolicyDriver<'p> {
    pub fn new(
        process: &'p mut PolicyProcess,
        episode: PolicyEpisode,
        jpeg: JpegEncoder,
        route: &EgoRoute,
        road_map: &RoadMap,
    ) -> PolicyDriver<'p> {
        let reads = process.reads;
        let rig = (reads.camera || reads.lidar).then(|| SensorRig {
            config: RigConfig {
                augmented_camera: false,
                ..RigConfig::transfuser(&episode.profile)
            },
            world: StaticWorld::build(road_map, episode.seed),
        });
        PolicyDriver {
            rig,
            jpeg,
            targets: TargetPlanner::new(route),
            controller: WaypointController::new(),
            held: None,
            creep: Creep::new(),
            safety_box: SafetyBox::for_vehicle(
                episode.profile.extent.length_m,
                episode.profile.extent.width_m,
            ),
            safety_box_occupied: false,
            reads,
            process,
            episode,
        }
    }

    /// Whether the sensors are drawn at this step (the policy is asked and reads one).
    fn draws_sensors(&self, step: u64) -> bool {
        self.asks(step) && (self.reads.camera || self.reads.lidar)
    }

    /// Whether the policy is asked at this step.
    fn asks(&self, step: u64) -> bool {
        step.is_multiple_of(self.episode.every_steps) || self.held.is_none()
    }

    fn observe(
        &mut self,
        obs: &Observation<'_>,
        ego: Pose2,
        target_ego: Vec2,
        command: u32,
    ) -> Result<ObservationMessage, DriveError> {
        let draw = Draw {
            camera: self.reads.camera,
            lidar: self.reads.lidar,
        };
        let frame = if let Some(rig) = &self.rig {
            let lights = obs
                .lights
                .ok_or("the policy driver was not given the lights")?;
            rig.capture_some(ego, obs.nearby, lights, self.episode.seed ^ obs.step, draw)
        } else {
            mvdata_sim::sensors::rig::PartialFrame {
                lidar: None,
                image: None,
            }
        };
        if self.episode.creep {
            self.safety_box_occupied = match &frame.lidar {
                Some((points, _)) => points.iter().any(|p| self.safety_box.contains(p)),
                None => obs.nearby.iter().any(|a| self.safety_box.overlaps(ego, a)),
            };
        }
        let rgb_jpeg = match &frame.image {
            Some(image) => Some(self.jpeg.encode(image)?),
            None => None,
        };
        let privileged = mvdata_sim::privileged::observe(obs, self.episode.profile.extent.length_m);
        let fields = PrivilegedFields::of(&m::privileged(obs.time_s, &privileged));
        let p = &self.episode.physics;
        Ok(ObservationMessage {
            kind: "observation".into(),
            rgb_jpeg,
            lidar_bev: frame.lidar.map(|(_, bev)| Array::u8(&[2, 256, 256], bev)),
            target_point: Array::f32(&[2], [target_ego.x as f32, target_ego.y as f32]),
            command,
            speed: obs.state.speed_mps() as f32,
            physics: p.normalized.clone(),
            physics_mask: p.mask.clone(),
            physics_raw: p.raw.clone(),
            vehicle: self.episode.profile.id.clone(),
            episode: self.episode.episode.clone(),
            time_s: obs.time_s,
            step: obs.step,
            route: fields.route,
            light_state: fields.light_state,
            light_distance_m: fields.light_distance_m,
            actors: fields.actors,
            actors_mask: fields.actors_mask,
            speed_limit_mps: fields.speed_limit_mps,
        })
    }
}

fn to_world(ego: Pose2, p: Vec2) -> Vec2 {
    ego.position + p.rotated(ego.yaw_rad)
}

impl Driver for PolicyDriver<'_> {
    fn wants_lights(&self, step: u64) -> bool {
        self.draws_sensors(step)
    }

    fn drive(&mut self, obs: &Observation<'_>) -> Result<(Control, Plan), DriveError> {
        let s = obs.state;
        let ego = Pose2 {
            position: s.position_m,
            yaw_rad: s.yaw_rad,
        };
        // Updated every step, as the recorder's (it pops the points passed).
        let targets = self.targets.update(ego.position);
        let fresh = self.asks(obs.step);
        if fresh {
            let message = self.observe(
                obs,
                ego,
                to_ego(ego, targets.target),
                targets.command as u32,
            )?;
            let reply = self
                .process
                .request(&message, "action", self.episode.timeout)?;
            let action = action_of(&reply).map_err(PolicyError::Bad)?;
            self.held = Some(match action {
                Action::Waypoints {
                    waypoints,
                    target_speed_mps,
                } => Held::Waypoints {
                    world: waypoints.iter().map(|w| to_world(ego, *w)).collect(),
                    target_speed_mps,
                },
                Action::Control(c) => Held::Control(c),
            });
        }
        let speed_mps = s.speed_mps();
        let held = self.held.as_ref().expect("asked at the first step");
        let (control, step) = match held {
            Held::Waypoints {
                world,
                target_speed_mps,
            } => {
                let ego_points: Vec<Vec2> = world.iter().map(|w| to_ego(ego, *w)).collect();
                let (control, readout) =
                    self.controller
                        .control(&ego_points, *target_speed_mps, speed_mps);
                let (control, creep) = if self.episode.creep {
                    self.creep
                        .step(control, speed_mps, self.safety_box_occupied)
                } else {
                    (control, CreepState::Off)
                };
                (
                    control,
                    PolicyStep {
                        fresh,
                        waypoints_ego_m: ego_points,
                        target_speed_mps: *target_speed_mps,
                        control: None,
                        desired_speed_mps: readout.desired_speed_mps,
                        aim_ego_m: readout.aim_ego_m,
                        creep,
                    },
                )
            }
            Held::Control(c) => (
                *c,
                PolicyStep {
                    fresh,
                    waypoints_ego_m: Vec::new(),
                    target_speed_mps: None,
                    control: Some(*c),
                    desired_speed_mps: 0.0,
                    aim_ego_m: Vec2::default(),
                    creep: CreepState::Off,
                },
            ),
        };
        let point = &obs.route.points[obs.progress.index];
        let plan = Plan {
            path: step
                .waypoints_ego_m
                .iter()
                .map(|w| PlanPoint {
                    position: to_world(ego, *w),
                    speed_mps: step.desired_speed_mps,
                })
                .collect(),
            target_speed_mps: step.desired_speed_mps,
            aim_point: to_world(ego, step.aim_ego_m),
            command: targets.command,
            in_junction: point.in_junction,
            vehicle_hazard: false,
            walker_hazard: false,
            light_hazard: false,
            leader: None,
            blocker: None,
            policy: Some(step),
        };
        Ok((control, plan))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ego_and_world_frames_invert_each_other() {
        let ego = Pose2 {
            position: Vec2::new(10.0, -4.0),
            yaw_rad: 0.7,
        };
        let p = Vec2::new(3.0, 1.5);
        let back = to_ego(ego, to_world(ego, p));
        assert!((back - p).norm() < 1e-12);
        // Ahead of a vehicle heading +y is +y in the world.
        let north = Pose2 {
            position: Vec2::default(),
            yaw_rad: std::f64::consts::FRAC_PI_2,
        };
        assert!((to_world(north, Vec2::new(2.0, 0.0)) - Vec2::new(0.0, 2.0)).norm() < 1e-12);
    }

    #[test]
    fn physics_inputs_are_the_shard_samples_normalised_masked_and_raw_vectors() {
        let profile = mvdata_schemas::catalogue()
            .iter()
            .find(|p| p.id == "vehicle.lincoln.mkz_2017")
            .unwrap()
            .clone();
        let layout = PhysicsLayout::default();
        let v = layout.vector(&profile).unwrap();
        let n = v.values.len();
        let bounds = Bounds {
            dimension_names: layout.names(),
            min: vec![0.0; n],
            max: v.values.iter().map(|x| 2.0 * x.abs().max(1.0)).collect(),
        };
        let p = PhysicsInputs::of(&profile, layout, &bounds).unwrap();
        assert_eq!(p.raw.shape, vec![n as u32]);
        let norm = p.normalized.as_f32();
        let mass = layout.names().iter().position(|n| n == "mass_kg").unwrap();
        assert!((norm[mass] - 0.5).abs() < 1e-6, "mass normalises to 0.5");
        for (m, x) in p.mask.data.iter().zip(&norm) {
            if *m == 0 {
                assert_eq!(*x, 0.0, "padded entries are 0");
            }
        }
        assert!(p.mask.data.contains(&0) && p.mask.data.contains(&1));
    }
}
