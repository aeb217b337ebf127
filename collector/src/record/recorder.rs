//! The episode recorder: an observer of the episode loop that writes every step's state,
//! control, plan, targets, signals and transforms, and every 5th step (4 Hz) the sensors, to
//! one MCAP file; the physics message first and the summary last.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::mv;
use mvdata_schemas::{PhysicsLayout, VehicleProfile};
use mvdata_sim::Pose2;
use mvdata_sim::creep::CreepState;
use mvdata_sim::driver::Observation;
use mvdata_sim::geometry::Vec2;
use mvdata_sim::scene::LightState;
use mvdata_traffic::TrafficScene;

use crate::episode::{EpisodeSummary, StepView};
use mvdata_sim::infractions::InfractionKind;
use mvdata_sim::sensors::bev_semantic;
use mvdata_sim::sensors::camera::{CameraImage, CameraShift};
use mvdata_sim::sensors::rig::{RigConfig, SensorRig};
use mvdata_sim::sensors::world::StaticWorld;

use super::jpeg::JpegEncoder;
use super::messages::{self as m, mv_vec2, to_ego};
use super::stop_lines::stop_lines_near;
use super::targets::TargetPlanner;
use mvdata_schemas::topics::*;

use super::RecordError;
use super::writer::{EpisodeWriter, WriteError, WrittenFile};

/// What identifies an episode in its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMeta {
    pub episode: String,
    pub town: String,
    pub seed: u64,
    pub route_index: usize,
    pub route_length_m: f64,
    pub net_file: PathBuf,
}

/// Seconds spent per stage (for the benchmarks; never recorded, wall-clock is not
/// deterministic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RecordTimings {
    pub lidar_s: f64,
    pub camera_s: f64,
    pub encoding_s: f64,
    pub mcap_s: f64,
}

/// The augmented camera's messages of one sensor frame.
struct AugmentedMessages {
    shift: mv::CameraShift,
    rgb: fg::CompressedImage,
    depth: fg::RawImage,
    semantic: fg::RawImage,
    bev_semantic: fg::Grid,
}

impl AugmentedMessages {
    /// The images in the augmented camera's frame (the BEV label is placed in the ego's).
    fn in_frame(mut self, frame_id: &str) -> Self {
        self.rgb.frame_id = frame_id.into();
        self.depth.frame_id = frame_id.into();
        self.semantic.frame_id = frame_id.into();
        self
    }
}

/// Records one episode.
#[derive(Debug)]
pub struct Recorder {
    writer: EpisodeWriter,
    profile: VehicleProfile,
    rig_config: RigConfig,
    rig: Option<SensorRig>,
    image: Option<CameraImage>,
    augmented: Option<CameraImage>,
    jpeg: JpegEncoder,
    targets: Option<TargetPlanner>,
    meta: EpisodeMeta,
    frames: u64,
    pub timings: RecordTimings,
}

fn ns(time_s: f64) -> u64 {
    (time_s * 1e9).round() as u64
}

fn light_state_of(states: &BTreeMap<String, String>, tls: &str, index: usize) -> LightState {
    states
        .get(tls)
        .and_then(|s| s.chars().nth(index))
        .map_or(LightState::Off, LightState::from_sumo)
}

impl Recorder {
    /// Starts the file: metadata, the SUMO network as an attachment, the physics message.
    pub fn create(
        path: &Path,
        profile: &VehicleProfile,
        meta: EpisodeMeta,
        rig_config: RigConfig,
        layout: PhysicsLayout,
    ) -> Result<Recorder, RecordError> {
        let mut writer = EpisodeWriter::create(path)?;
        let net = mvdata_traffic::net_check::read_net_xml(&meta.net_file).map_err(|source| {
            RecordError::Net {
                path: meta.net_file.clone(),
                source,
            }
        })?;
        let fields: BTreeMap<String, String> = [
            ("episode", meta.episode.clone()),
            ("vehicle", profile.id.clone()),
            ("vehicle_role", profile.role.as_str().to_owned()),
            ("town", meta.town.clone()),
            ("seed", meta.seed.to_string()),
            ("route_index", meta.route_index.to_string()),
            ("route_length_m", meta.route_length_m.to_string()),
            ("software", format!("mvdata {}", env!("CARGO_PKG_VERSION"))),
            (
                "simulator",
                "SUMO 1.28.0 (libsumo) for traffic; mvdata dynamics for the ego".to_owned(),
            ),
            ("step_length_s", mvdata_sim::STEP_LENGTH_S.to_string()),
            ("sensor_every_steps", SENSOR_EVERY_STEPS.to_string()),
            ("lidar", serde_json::to_string(&rig_config.lidar)?),
            ("camera", serde_json::to_string(&rig_config.camera)?),
            ("camera_noise", rig_config.camera_noise.to_string()),
            ("camera_recorded", rig_config.camera_on.to_string()),
            (
                "look",
                serde_json::to_string(&mvdata_sim::sensors::look::Look::draw(meta.seed))?,
            ),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_owned(), v))
        .collect();
        writer.write_metadata(METADATA_EPISODE, fields)?;
        writer.attach(&format!("{}.net.xml", meta.town), "application/xml", &net)?;
        writer.write_mv(VEHICLE_PHYSICS, 0, &m::vehicle_physics(profile, layout)?)?;
        Ok(Recorder {
            writer,
            profile: profile.clone(),
            rig_config,
            rig: None,
            image: None,
            augmented: None,
            jpeg: JpegEncoder::new()?,
            targets: None,
            meta,
            frames: 0,
            timings: RecordTimings::default(),
        })
    }

    /// Sensor frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Writes one step.
    pub fn on_step(
        &mut self,
        view: &StepView<'_>,
        scene: &mut TrafficScene,
    ) -> Result<(), RecordError> {
        let t = ns(view.time_s);
        let s = view.state;
        let ego = Pose2 {
            position: s.position_m,
            yaw_rad: s.yaw_rad,
        };
        let route = view.route;
        let point = &route.points[view.progress.index];
        let started = Instant::now();

        self.writer.write_mv(
            EGO_STATE,
            t,
            &mv::EgoState {
                time_s: view.time_s,
                position_world_m: Some(mv_vec2(ego.position)),
                yaw_rad: s.yaw_rad,
                speed_mps: s.speed_mps(),
                velocity_ego_mps: Some(mv::Vec2 {
                    x: s.velocity_body_mps.x,
                    y: s.velocity_body_mps.y,
                }),
                yaw_rate_rad_per_s: s.yaw_rate_rad_per_s,
                accel_ego_mps2: Some(mv::Vec2 {
                    x: s.accel_body_mps2.x,
                    y: s.accel_body_mps2.y,
                }),
                steer_angle_rad: s.steer_angle_rad,
                gear: s.gear as u32,
                engine_rpm: s.engine_rpm,
                route_s_m: view.progress.s_m,
                route_lateral_m: view.progress.lateral_m,
                in_junction: point.in_junction,
                speed_limit_mps: point.speed_limit_mps,
            },
        )?;
        let c = view.control;
        self.writer.write_mv(
            EGO_CONTROL,
            t,
            &mv::EgoControl {
                time_s: view.time_s,
                throttle: c.throttle,
                steer: c.steer,
                brake: c.brake,
            },
        )?;
        let plan = view.plan;
        self.writer.write_mv(
            EXPERT_PLAN,
            t,
            &mv::ExpertPlan {
                time_s: view.time_s,
                path: plan
                    .path
                    .iter()
                    .map(|p| mv::PlanPoint {
                        position_ego_m: Some(mv_vec2(to_ego(ego, p.position))),
                        speed_mps: p.speed_mps,
                    })
                    .collect(),
                target_speed_mps: plan.target_speed_mps,
                aim_point_ego_m: Some(mv_vec2(to_ego(ego, plan.aim_point))),
                command: plan.command as u32,
                in_junction: plan.in_junction,
                vehicle_hazard: plan.vehicle_hazard,
                walker_hazard: plan.walker_hazard,
                light_hazard: plan.light_hazard,
                leader_id: plan.leader.clone().unwrap_or_default(),
                blocker_id: plan.blocker.clone().unwrap_or_default(),
            },
        )?;
        if let Some(policy) = &plan.policy {
            self.writer.write_mv(
                POLICY_ACTION,
                t,
                &mv::PolicyAction {
                    time_s: view.time_s,
                    fresh: policy.fresh,
                    waypoints_ego_m: policy.waypoints_ego_m.iter().map(|w| mv_vec2(*w)).collect(),
                    has_target_speed: policy.target_speed_mps.is_some(),
                    target_speed_mps: policy.target_speed_mps.unwrap_or_default(),
                    has_control: policy.control.is_some(),
                    control: policy.control.map(|c| mv::EgoControl {
                        time_s: view.time_s,
                        throttle: c.throttle,
                        steer: c.steer,
                        brake: c.brake,
                    }),
                    desired_speed_mps: policy.desired_speed_mps,
                    aim_ego_m: Some(mv_vec2(policy.aim_ego_m)),
                    creeping: policy.creep == CreepState::Creeping,
                    creep_held: policy.creep == CreepState::Blocked,
                },
            )?;
        }
        let targets = self
            .targets
            .get_or_insert_with(|| TargetPlanner::new(route));
        let targets = targets.update(ego.position);
        self.writer.write_mv(
            ROUTE_TARGET,
            t,
            &mv::RouteTarget {
                time_s: view.time_s,
                target_point_ego_m: Some(mv_vec2(to_ego(ego, targets.target))),
                target_point_next_ego_m: Some(mv_vec2(to_ego(ego, targets.next))),
                command: targets.command as u32,
                next_command: targets.next_command as u32,
                route_ego_m: route.points[view.progress.index..]
                    .iter()
                    .take(20)
                    .map(|p| mv_vec2(to_ego(ego, p.position)))
                    .collect(),
            },
        )?;
        let front_s = view.progress.s_m + self.profile.extent.length_m / 2.0;
        self.writer.write_mv(
            TRAFFIC_LIGHTS,
            t,
            &mv::TrafficLights {
                time_s: view.time_s,
                signals: view
                    .signals
                    .iter()
                    .filter(|sig| sig.stop_s_m >= front_s - 0.5)
                    .map(|sig| mv::SignalState {
                        tls_id: sig.signal.tls_id.clone(),
                        link_index: sig.signal.link_index as u32,
                        state: m::light_name(sig.state).into(),
                        distance_m: sig.stop_s_m - front_s,
                    })
                    .collect(),
            },
        )?;
        let privileged = mvdata_sim::privileged::observe(
            &Observation {
                step: view.step,
                time_s: view.time_s,
                state: view.state,
                route,
                progress: view.progress,
                nearby: view.nearby,
                signals: view.signals,
                lights: None,
            },
            self.profile.extent.length_m,
        );
        self.writer
            .write_mv(PRIVILEGED, t, &m::privileged(view.time_s, &privileged))?;
        let mounts = (
            self.rig_config.camera.mount_m,
            self.rig_config.lidar.mount_m,
        );
        let sensor_step = view.step.is_multiple_of(SENSOR_EVERY_STEPS);
        let shift = (sensor_step && self.rig_config.augmented_camera)
            .then(|| CameraShift::draw(self.meta.seed, view.step));
        let mut tf = m::transforms(t, ego, mounts.0, mounts.1);
        if let Some(shift) = shift {
            tf.transforms
                .push(m::augmented_camera_transform(t, mounts.0, shift));
        }
        self.writer.write_foxglove(TF, t, &tf)?;
        for event in view.scenario_events {
            self.writer.write_mv(
                SCENARIO_EVENTS,
                t,
                &mv::ScenarioEvent {
                    time_s: event.time_s,
                    kind: event.kind.name().into(),
                    actor: event.actor_id.clone(),
                    position_world_m: Some(mv_vec2(event.position)),
                },
            )?;
        }
        for event in view.events {
            self.writer.write_mv(
                INFRACTIONS,
                t,
                &mv::Infraction {
                    time_s: event.time_s,
                    kind: kind_name(event.kind).into(),
                    position_world_m: Some(mv_vec2(event.position)),
                    other: event.other.clone().unwrap_or_default(),
                    penalty: event.kind.penalty(),
                },
            )?;
        }
        self.timings.mcap_s += started.elapsed().as_secs_f64();

        if sensor_step {
            self.record_sensors(t, ego, shift, view, scene)?;
        }
        Ok(())
    }

    fn record_sensors(
        &mut self,
        t: u64,
        ego: Pose2,
        shift: Option<CameraShift>,
        view: &StepView<'_>,
        scene: &mut TrafficScene,
    ) -> Result<(), RecordError> {
        let rig_config = self.rig_config;
        let seed = self.meta.seed;
        let rig = self.rig.get_or_insert_with(|| SensorRig {
            config: rig_config,
            world: StaticWorld::build(&scene.road_map, seed),
        });
        let lights = scene.traffic_light_states()?;
        let started = Instant::now();
        let light = |tls: &str, i: usize| light_state_of(&lights, tls, i);
        let prisms = rig.world.frame_prisms(view.nearby, &light, ego.position);
        let points =
            mvdata_sim::sensors::lidar::scan(&rig.config.lidar, &prisms, ego, seed ^ view.step);
        let bev = mvdata_sim::sensors::bev::histogram(&points);
        let lidar_done = Instant::now();
        let c = &rig.config.camera;
        let camera_on = rig.config.camera_on;
        if camera_on {
            // Every pixel is drawn each frame: the image's buffers are reused.
            let image = self
                .image
                .get_or_insert_with(|| CameraImage::new(c.width, c.height));
            mvdata_sim::sensors::camera::render(c, &rig.world, &prisms, ego, image);
            if rig.config.camera_noise {
                rig.world.look.expose(&mut image.rgb, seed, 2 * view.step);
            }
        }
        // The BEV label, and TransFuser++'s augmented camera with the BEV label around it.
        let front_s = view.progress.s_m + self.profile.extent.length_m / 2.0;
        let stop_lines = stop_lines_near(&rig.world, ego, view.signals, front_s, &light);
        let governing = super::stop_lines::governing(&stop_lines);
        let bev_label = bev_semantic::render(&rig.world, ego, &governing, view.nearby);
        let augmented = shift.filter(|_| camera_on).map(|shift| {
            let image = self
                .augmented
                .get_or_insert_with(|| CameraImage::new(c.width, c.height));
            mvdata_sim::sensors::camera::render_shifted(c, &rig.world, &prisms, ego, shift, image);
            if rig.config.camera_noise {
                rig.world
                    .look
                    .expose(&mut image.rgb, seed, 2 * view.step + 1);
            }
            let label = bev_semantic::render(&rig.world, shift.apply(ego), &governing, view.nearby);
            (shift, label)
        });
        let camera_done = Instant::now();
        let front = match (&self.image, camera_on) {
            (Some(image), true) => Some((
                m::compressed_image(t, self.jpeg.encode(image)?),
                m::depth_image(t, image),
                m::semantic_image(t, image),
                m::calibration(t, c),
            )),
            _ => None,
        };
        let bev_semantic = m::bev_semantic_grid(t, &bev_label, CameraShift::default());
        let augmented = match (augmented, &self.augmented) {
            (Some((shift, label)), Some(image)) => Some(
                AugmentedMessages {
                    shift: m::camera_shift(view.time_s, shift),
                    rgb: m::compressed_image(t, self.jpeg.encode(image)?),
                    depth: m::depth_image(t, image),
                    semantic: m::semantic_image(t, image),
                    bev_semantic: m::bev_semantic_grid(t, &label, shift),
                }
                .in_frame(FRAME_CAMERA_AUG),
            ),
            _ => None,
        };
        let cloud = m::point_cloud(t, &points);
        let grid = m::bev_grid(t, &bev);
        let lamps: Vec<(String, Vec2, LightState)> = rig
            .world
            .posts
            .iter()
            .filter(|p| p.position.distance(ego.position) < 100.0)
            .map(|p| {
                (
                    format!("tls:{}#{}", p.tls_id, p.link_index),
                    p.position,
                    light(&p.tls_id, p.link_index),
                )
            })
            .collect();
        let palette = rig.world.look.vehicle_palette;
        let actors = m::scene_update(t, (view.nearby, palette), &lamps, &stop_lines);
        let encoded = Instant::now();
        // The light topics go with the state of the surrounding steps; depth and semantics get
        // a chunk of their own, and the point cloud is held for a chunk of eight sweeps (they
        // are most of the bytes), which readers that need only the other topics skip without
        // decompressing.
        if let Some((rgb, _, _, calibration)) = &front {
            self.writer.write_foxglove(CAMERA_RGB, t, rgb)?;
            self.writer
                .write_foxglove(CAMERA_CALIBRATION, t, calibration)?;
        }
        self.writer.write_foxglove(LIDAR_BEV, t, &grid)?;
        self.writer.write_foxglove(SCENE_ACTORS, t, &actors)?;
        self.writer.write_foxglove(BEV_SEMANTIC, t, &bev_semantic)?;
        if let Some(a) = &augmented {
            self.writer.write_mv(CAMERA_AUG_SHIFT, t, &a.shift)?;
            self.writer.write_foxglove(CAMERA_AUG_RGB, t, &a.rgb)?;
            self.writer
                .write_foxglove(BEV_SEMANTIC_AUG, t, &a.bev_semantic)?;
        }
        self.writer.end_chunk()?;
        if let Some((_, depth, semantic, _)) = &front {
            self.writer.write_foxglove(CAMERA_DEPTH, t, depth)?;
            self.writer.write_foxglove(CAMERA_SEMANTIC, t, semantic)?;
        }
        if let Some(a) = &augmented {
            self.writer.write_foxglove(CAMERA_AUG_DEPTH, t, &a.depth)?;
            self.writer
                .write_foxglove(CAMERA_AUG_SEMANTIC, t, &a.semantic)?;
        }
        self.writer.end_chunk()?;
        self.writer.hold_foxglove(LIDAR_POINTS, t, &cloud)?;
        let written = Instant::now();
        self.timings.lidar_s += (lidar_done - started).as_secs_f64();
        self.timings.camera_s += (camera_done - lidar_done).as_secs_f64();
        self.timings.encoding_s += (encoded - camera_done).as_secs_f64();
        self.timings.mcap_s += (written - encoded).as_secs_f64();
        self.frames += 1;
        Ok(())
    }

    /// Writes the summary and finishes the file.
    pub fn finish(mut self, summary: &EpisodeSummary) -> Result<WrittenFile, WriteError> {
        let mut counts: BTreeMap<&'static str, u32> = BTreeMap::new();
        for i in &summary.infractions {
            *counts.entry(kind_name(i.kind)).or_default() += 1;
        }
        let message = mv::EpisodeSummary {
            episode: self.meta.episode.clone(),
            vehicle: summary.vehicle.clone(),
            town: self.meta.town.clone(),
            seed: summary.seed,
            status: summary.scores.status().as_str().into(),
            end: summary.end.map_or("stopped", end_name).into(),
            route_completion: summary.scores.route_completion,
            infraction_penalty: summary.scores.infraction_penalty,
            driving_score: summary.scores.driving_score,
            outside_lane_pct: summary.scores.outside_lane_pct,
            steps: summary.steps,
            frames: self.frames,
            duration_s: summary.time_s,
            route_length_m: summary.route_length_m,
            infractions: counts
                .into_iter()
                .map(|(kind, count)| mv::InfractionCount {
                    kind: kind.into(),
                    count,
                })
                .collect(),
            standing: summary
                .standing
                .iter()
                .map(|s| mv::StandingSpell {
                    start_s: s.start_s,
                    duration_s: s.duration_s,
                    route_s_m: s.route_s_m,
                    position_m: Some(mv_vec2(s.position_m)),
                    in_junction: s.in_junction,
                    reason: s.reason.as_str().into(),
                    actor_id: s.actor.clone().unwrap_or_default(),
                })
                .collect(),
        };
        let t = ns(summary.time_s);
        self.writer.write_mv(EPISODE_SUMMARY, t, &message)?;
        self.writer.finish()
    }
}

/// The snake-case name of an infraction kind (as in the summary JSON).
pub fn kind_name(kind: InfractionKind) -> &'static str {
    match kind {
        InfractionKind::CollisionVehicle => "collision_vehicle",
        InfractionKind::CollisionStatic => "collision_static",
        InfractionKind::CollisionPedestrian => "collision_pedestrian",
        InfractionKind::RedLight => "red_light",
        InfractionKind::StopSign => "stop_sign",
        InfractionKind::RouteDeviation => "route_deviation",
        InfractionKind::Blocked => "blocked",
        InfractionKind::RouteTimeout => "route_timeout",
    }
}

pub fn end_name(end: mvdata_sim::infractions::EpisodeEnd) -> &'static str {
    use mvdata_sim::infractions::EpisodeEnd::*;
    match end {
        Completed => "completed",
        RouteDeviation => "route_deviation",
        Blocked => "blocked",
        RouteTimeout => "route_timeout",
    }
}
