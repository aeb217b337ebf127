//! An episode file as a Rerun recording: camera images, BEV grid, a 3D world with the road map,
//! the ego, nearby actors, LiDAR points, the expert's plan and the waypoint labels, plots of the
//! ego's state and control, the vehicle physics and the infractions.

use std::convert::Infallible;
use std::path::Path;

use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::mv;
use mvdata_schemas::topics::{self, Topic};

use super::layout::{self, paths};
use super::style::{self, PLAN_COLOR, POLICY_COLOR, TARGET_COLOR, WAYPOINT_COLOR};
use super::{InspectError, Sink};
use crate::decode::{self, Message, ReadError};
use crate::episode::{EpisodeError, PoseSample, pose_of};
use crate::labels::{self, LabelConfig};
use crate::mcap_io::{check_magic, precheck_chunks};

/// What was logged.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EpisodeRecording {
    /// 20 Hz steps (ego states).
    pub steps: u64,
    /// 4 Hz sensor frames (camera images).
    pub frames: u64,
    pub infractions: u64,
}

/// Timing of the episode, from its `mvdata.episode` metadata (TransFuser++ defaults otherwise).
#[derive(Debug, Clone, Copy)]
struct Clock {
    step_ns: u64,
    sensor_every_steps: u64,
}

impl Clock {
    /// Sets the three timelines for a message at `t_ns`.
    fn set(&self, rec: &rerun::RecordingStream, t_ns: u64) {
        let step = (t_ns + self.step_ns / 2) / self.step_ns;
        rec.set_duration_secs("sim_time", t_ns as f64 * 1e-9);
        rec.set_time_sequence("step", step as i64);
        rec.set_time_sequence("frame", (step / self.sensor_every_steps) as i64);
    }
}

/// Converts the episode at `path` into a recording on `sink`.
pub fn log_episode(path: &Path, sink: &Sink) -> Result<EpisodeRecording, InspectError> {
    let err = |what: String| EpisodeError {
        path: path.to_owned(),
        what,
    };
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read: {e}")))?;
    check_magic(&bytes[..]).map_err(|e| err(e.0))?;
    precheck_chunks(&bytes).map_err(|e| err(e.0))?;
    let summary = mcap::Summary::read(&bytes)
        .map_err(|e| err(format!("corrupt MCAP summary: {e}")))?
        .ok_or_else(|| err("no MCAP summary (an unfinished file?)".into()))?;
    let clock = clock(&bytes, &summary);
    let poses = poses(&bytes).map_err(|e| err(mvdata_schemas::error_chain(&e)))?;
    let name = path
        .file_stem()
        .map_or_else(|| "episode".into(), |s| s.to_string_lossy().into_owned());
    let net = attached_net(&bytes, &summary)
        .map(|xml| super::road_lines(&xml))
        .transpose()
        .map_err(|e| err(mvdata_schemas::error_chain(&e)))?;
    super::record(sink, &name, layout::blueprint(), |rec| {
        layout::log_statics(rec)?;
        if let Some(lines) = &net {
            layout::log_road(rec, lines)?;
        }
        let mut logger = Logger {
            rec,
            clock,
            poses: &poses,
            labels: LabelConfig::default(),
            counts: EpisodeRecording::default(),
        };
        let mut handle = |t: u64, message: Message| logger.message(t, message);
        decode::for_each_of(&bytes[..], &LOGGED, &mut handle).map_err(|e| match e {
            ReadError::Mcap(e) => InspectError::from(err(e.0)),
            ReadError::Decode(e) => InspectError::from(err(mvdata_schemas::error_chain(&e))),
            ReadError::Handler(e) => e,
        })?;
        Ok(logger.counts)
    })
}

/// The 20 Hz ego poses (for the waypoint labels at each frame).
fn poses(bytes: &[u8]) -> Result<Vec<PoseSample>, ReadError<Infallible>> {
    let mut poses = Vec::new();
    decode::for_each_of(bytes, &[Topic::EgoState], &mut |_, message| {
        if let Message::EgoState(s) = message {
            poses.push(pose_of(&s));
        }
        Ok(())
    })?;
    Ok(poses)
}

fn clock(bytes: &[u8], summary: &mcap::Summary) -> Clock {
    let mut clock = Clock {
        step_ns: 50_000_000,
        sensor_every_steps: 5,
    };
    let Some(meta) = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == topics::METADATA_EPISODE)
        .filter(|m| in_file(bytes, m.offset, m.length))
        .and_then(|m| mcap::read::metadata(bytes, m).ok())
    else {
        return clock;
    };
    if let Some(step_s) = meta
        .metadata
        .get("step_length_s")
        .and_then(|s| s.parse::<f64>().ok())
        .filter(|s| *s > 0.0 && *s < 10.0)
    {
        clock.step_ns = (step_s * 1e9).round() as u64;
    }
    if let Some(every) = meta
        .metadata
        .get("sensor_every_steps")
        .and_then(|s| s.parse::<u64>().ok())
        .filter(|n| *n > 0)
    {
        clock.sensor_every_steps = every;
    }
    clock
}

/// The attached SUMO network, if any.
fn attached_net(bytes: &[u8], summary: &mcap::Summary) -> Option<Vec<u8>> {
    summary
        .attachment_indexes
        .iter()
        .find(|a| a.name.ends_with(".net.xml"))
        .filter(|a| in_file(bytes, a.offset, a.length))
        .and_then(|a| mcap::read::attachment(bytes, a).ok())
        .map(|a| a.data.into_owned())
}

fn in_file(bytes: &[u8], offset: u64, length: u64) -> bool {
    offset
        .checked_add(length)
        .is_some_and(|end| end <= bytes.len() as u64)
}

/// The topics the recording shows (the others are not decoded).
const LOGGED: [Topic; 15] = [
    Topic::EgoState,
    Topic::EgoControl,
    Topic::ExpertPlan,
    Topic::PolicyAction,
    Topic::RouteTarget,
    Topic::VehiclePhysics,
    Topic::Infractions,
    Topic::EpisodeSummary,
    Topic::CameraRgb,
    Topic::CameraDepth,
    Topic::CameraSemantic,
    Topic::LidarPoints,
    Topic::LidarBev,
    Topic::BevSemantic,
    Topic::SceneActors,
];

/// Logs each message as it comes.
struct Logger<'a> {
    rec: &'a rerun::RecordingStream,
    clock: Clock,
    poses: &'a [PoseSample],
    labels: LabelConfig,
    counts: EpisodeRecording,
}

impl Logger<'_> {
    fn message(&mut self, t: u64, message: Message) -> Result<(), InspectError> {
        self.clock.set(self.rec, t);
        match message {
            Message::EgoState(m) => self.ego_state(&m),
            Message::EgoControl(m) => self.control(&m),
            Message::ExpertPlan(m) => self.plan(&m),
            Message::PolicyAction(m) => self.policy_action(&m),
            Message::RouteTarget(m) => self.target(&m),
            Message::VehiclePhysics(m) => self.physics(&m),
            Message::Infraction(m) => self.infraction(&m),
            Message::EpisodeSummary(m) => self.summary(&m),
            Message::CameraRgb(m) => self.rgb(&m, t),
            Message::CameraDepth(m) => self.depth(&m),
            Message::CameraSemantic(m) => self.semantic(&m),
            Message::LidarPoints(m) => self.points(&m),
            Message::LidarBev(m) => self.bev(&m),
            Message::BevSemantic(m) => self.bev_semantic(&m),
            Message::SceneActors(m) => self.actors(&m),
            _ => Ok(()),
        }
    }

    fn log(&self, path: &str, what: &impl rerun::AsComponents) -> Result<(), InspectError> {
        self.rec.log(path, what).map_err(InspectError::rerun)
    }

    fn scalar(&self, path: &str, value: f64) -> Result<(), InspectError> {
        self.log(path, &rerun::Scalars::single(value))
    }

    fn ego_state(&mut self, s: &mv::EgoState) -> Result<(), InspectError> {
        self.counts.steps += 1;
        let p = s.position_world_m.unwrap_or_default();
        self.log(
            paths::EGO,
            &rerun::Transform3D::from_translation_rotation(
                [p.x as f32, p.y as f32, 0.0],
                rerun::RotationAxisAngle::new(
                    [0.0, 0.0, 1.0],
                    rerun::Angle::from_radians(s.yaw_rad as f32),
                ),
            ),
        )?;
        self.scalar(paths::SPEED, s.speed_mps)?;
        self.scalar(paths::SPEED_LIMIT, s.speed_limit_mps)?;
        self.scalar(paths::GEAR, f64::from(s.gear))?;
        self.scalar(paths::RPM, s.engine_rpm)
    }

    fn control(&self, c: &mv::EgoControl) -> Result<(), InspectError> {
        self.scalar(paths::THROTTLE, c.throttle)?;
        self.scalar(paths::STEER, c.steer)?;
        self.scalar(paths::BRAKE, c.brake)
    }

    fn plan(&self, plan: &mv::ExpertPlan) -> Result<(), InspectError> {
        self.scalar(paths::TARGET_SPEED, plan.target_speed_mps)?;
        let path: Vec<[f32; 3]> = plan
            .path
            .iter()
            .map(|p| {
                let q = p.position_ego_m.unwrap_or_default();
                [q.x as f32, q.y as f32, 0.1]
            })
            .collect();
        self.log(
            paths::PLAN,
            &rerun::LineStrips3D::new([path])
                .with_colors([PLAN_COLOR])
                .with_labels([format!("plan, {:.1} m/s", plan.target_speed_mps)]),
        )?;
        let aim = plan.aim_point_ego_m.unwrap_or_default();
        self.log(
            paths::AIM,
            &rerun::Points3D::new([[aim.x as f32, aim.y as f32, 0.1]])
                .with_colors([PLAN_COLOR])
                .with_radii([0.3]),
        )
    }

    /// A learned policy's waypoints (episodes of `mvcollect evaluate --policy --record`), next to
    /// the waypoints the vehicle then drove.
    fn policy_action(&self, a: &mv::PolicyAction) -> Result<(), InspectError> {
        let points: Vec<[f32; 3]> = a
            .waypoints_ego_m
            .iter()
            .map(|p| [p.x as f32, p.y as f32, 0.15])
            .collect();
        let label = match (a.has_control, a.has_target_speed) {
            (true, _) => "policy: direct controls".to_owned(),
            (false, true) => format!("policy, {:.1} m/s asked", a.target_speed_mps),
            (false, false) => format!("policy, {:.1} m/s", a.desired_speed_mps),
        };
        let n = points.len();
        self.log(
            paths::POLICY,
            &rerun::Points3D::new(points)
                .with_colors([POLICY_COLOR])
                .with_radii([0.2])
                .with_labels(
                    std::iter::once(label)
                        .chain(std::iter::repeat_n(String::new(), n.saturating_sub(1))),
                ),
        )
    }

    fn target(&self, r: &mv::RouteTarget) -> Result<(), InspectError> {
        let tp = r.target_point_ego_m.unwrap_or_default();
        let next = r.target_point_next_ego_m.unwrap_or_default();
        self.log(
            paths::TARGETS,
            &rerun::Points3D::new([
                [tp.x as f32, tp.y as f32, 0.2],
                [next.x as f32, next.y as f32, 0.2],
            ])
            .with_colors([TARGET_COLOR])
            .with_radii([0.5, 0.3])
            .with_labels([
                format!("target: {}", style::command_name(r.command)),
                format!("next: {}", style::command_name(r.next_command)),
            ]),
        )?;
        self.log(
            paths::BEV_TARGET,
            &rerun::Points2D::new([style::bev_pixel([tp.x as f32, tp.y as f32])])
                .with_colors([TARGET_COLOR])
                .with_radii([3.0]),
        )?;
        let route: Vec<[f32; 3]> = r
            .route_ego_m
            .iter()
            .map(|p| [p.x as f32, p.y as f32, 0.05])
            .collect();
        self.log(
            paths::ROUTE,
            &rerun::LineStrips3D::new([route]).with_colors([rerun::Color::from_rgb(60, 220, 60)]),
        )
    }

    fn physics(&self, v: &mv::VehiclePhysics) -> Result<(), InspectError> {
        let (half_l, half_w, half_h) = (v.length_m / 2.0, v.width_m / 2.0, v.height_m / 2.0);
        self.rec
            .log_static(
                paths::EGO_BOX,
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [[0.0, 0.0, half_h as f32]],
                    [[half_l as f32, half_w as f32, half_h as f32]],
                )
                .with_colors([rerun::Color::from_rgb(255, 255, 255)])
                .with_labels([v.id.clone()]),
            )
            .map_err(InspectError::rerun)?;
        self.rec
            .log_static(
                paths::PHYSICS,
                &rerun::TextDocument::from_markdown(physics_markdown(v)),
            )
            .map_err(InspectError::rerun)
    }

    fn infraction(&mut self, i: &mv::Infraction) -> Result<(), InspectError> {
        self.counts.infractions += 1;
        let p = i.position_world_m.unwrap_or_default();
        let other = if i.other.is_empty() {
            String::new()
        } else {
            format!(" with {}", i.other)
        };
        self.log(
            paths::INFRACTIONS,
            &rerun::TextLog::new(format!(
                "{}{other} at ({:.1}, {:.1}) m, t = {:.2} s, penalty {}",
                i.kind, p.x, p.y, i.time_s, i.penalty
            ))
            .with_level(rerun::TextLogLevel::WARN),
        )
    }

    fn summary(&self, s: &mv::EpisodeSummary) -> Result<(), InspectError> {
        let markdown = format!(
            "# {}\n\n| | |\n|---|---|\n| vehicle | {} |\n| town | {} |\n| status | {} |\n\
             | end | {} |\n| route completion | {:.1} % |\n| infraction penalty | {:.3} |\n\
             | driving score | {:.1} |\n| steps | {} |\n| frames | {} |\n",
            s.episode,
            s.vehicle,
            s.town,
            s.status,
            s.end,
            s.route_completion,
            s.infraction_penalty,
            s.driving_score,
            s.steps,
            s.frames,
        );
        self.log(
            paths::SUMMARY,
            &rerun::TextDocument::from_markdown(markdown),
        )?;
        // The log's last line, so it is never empty: how many events it holds.
        self.log(
            paths::INFRACTIONS,
            &rerun::TextLog::new(format!(
                "end of episode ({}): {} infraction(s), status {}",
                s.end, self.counts.infractions, s.status
            ))
            .with_level(rerun::TextLogLevel::INFO),
        )
    }

    fn rgb(&mut self, image: &fg::CompressedImage, t: u64) -> Result<(), InspectError> {
        self.counts.frames += 1;
        self.log(
            paths::RGB,
            &rerun::EncodedImage::from_file_contents(image.data.to_vec())
                .with_media_type(rerun::MediaType::JPEG),
        )?;
        // The labels a trainer gets for this frame (empty once the horizon passes the end).
        let waypoints =
            labels::waypoints(self.poses, t as f64 * 1e-9, &self.labels).unwrap_or_default();
        self.log(
            paths::WAYPOINTS,
            &rerun::Points3D::new(waypoints.iter().map(|w| [w[0], w[1], 0.15]))
                .with_colors([WAYPOINT_COLOR])
                .with_radii([0.25]),
        )?;
        self.log(
            paths::BEV_WAYPOINTS,
            &rerun::Points2D::new(waypoints.iter().map(|w| style::bev_pixel(*w)))
                .with_colors([WAYPOINT_COLOR])
                .with_radii([1.5]),
        )
    }

    fn depth(&self, image: &fg::RawImage) -> Result<(), InspectError> {
        self.log(
            paths::DEPTH,
            &rerun::DepthImage::new(
                image.data.to_vec(),
                rerun::ImageFormat::depth([image.width, image.height], rerun::ChannelDatatype::F32),
            )
            .with_meter(1.0)
            .with_depth_range([0.0, 100.0]),
        )
    }

    fn semantic(&self, image: &fg::RawImage) -> Result<(), InspectError> {
        self.log(
            paths::SEMANTIC,
            &rerun::SegmentationImage::new(
                image.data.to_vec(),
                rerun::ImageFormat::segmentation(
                    [image.width, image.height],
                    rerun::ChannelDatatype::U8,
                ),
            ),
        )
    }

    fn points(&self, cloud: &fg::PointCloud) -> Result<(), InspectError> {
        let Ok(positions) = decode::cloud_xyz(cloud) else {
            return Ok(());
        };
        let colors: Vec<rerun::Color> = positions.iter().map(|p| height_color(p[2])).collect();
        self.log(
            paths::LIDAR,
            &rerun::Points3D::new(positions)
                .with_colors(colors)
                .with_radii([rerun::Radius::new_ui_points(1.0)]),
        )
    }

    fn bev(&self, grid: &fg::Grid) -> Result<(), InspectError> {
        let n = style::BEV_CELLS * style::BEV_CELLS;
        if grid.data.len() != 2 * n || grid.cell_stride != 2 {
            return Ok(());
        }
        let mut bev = vec![0u8; 2 * n];
        for (i, cell) in grid.data.chunks_exact(2).enumerate() {
            bev[i] = cell[0];
            bev[n + i] = cell[1];
        }
        self.log(paths::BEV_GRID, &style::bev_tensor(&bev))?;
        self.log(paths::BEV_IMAGE, &style::bev_image(&bev))
    }

    /// The BEV label as a segmentation image (row 0 ahead, column 0 left, as the LiDAR BEV).
    fn bev_semantic(&self, grid: &fg::Grid) -> Result<(), InspectError> {
        let cells = grid.column_count;
        if grid.cell_stride != 1 || grid.data.len() != (cells * cells) as usize {
            return Ok(());
        }
        self.log(
            paths::BEV_SEMANTIC,
            &rerun::SegmentationImage::new(
                grid.data.to_vec(),
                rerun::ImageFormat::segmentation([cells, cells], rerun::ChannelDatatype::U8),
            ),
        )
    }

    fn actors(&self, update: &fg::SceneUpdate) -> Result<(), InspectError> {
        let mut vehicles = Boxes::default();
        let mut lights = Boxes::default();
        for entity in &update.entities {
            let is_light = entity.metadata.iter().any(|kv| kv.key == "state");
            let label = entity
                .metadata
                .iter()
                .find(|kv| kv.key == "state")
                .map_or_else(|| entity.id.clone(), |kv| kv.value.clone());
            for cube in &entity.cubes {
                let target = if is_light { &mut lights } else { &mut vehicles };
                target.push(cube, label.clone());
            }
        }
        self.log(paths::VEHICLES, &vehicles.archetype())?;
        self.log(paths::LIGHTS, &lights.archetype())
    }
}

/// Oriented boxes gathered from SceneUpdate cubes.
#[derive(Default)]
struct Boxes {
    centers: Vec<[f32; 3]>,
    half_sizes: Vec<[f32; 3]>,
    rotations: Vec<rerun::Quaternion>,
    colors: Vec<rerun::Color>,
    labels: Vec<String>,
}

impl Boxes {
    fn push(&mut self, cube: &fg::CubePrimitive, label: String) {
        let pose = cube.pose.unwrap_or_default();
        let p = pose.position.unwrap_or_default();
        let q = pose.orientation.unwrap_or_default();
        let s = cube.size.unwrap_or_default();
        let c = cube.color.unwrap_or_default();
        let byte = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
        self.centers.push([p.x as f32, p.y as f32, p.z as f32]);
        self.half_sizes
            .push([s.x as f32 / 2.0, s.y as f32 / 2.0, s.z as f32 / 2.0]);
        self.rotations.push(rerun::Quaternion::from_xyzw([
            q.x as f32, q.y as f32, q.z as f32, q.w as f32,
        ]));
        self.colors
            .push(rerun::Color::from_rgb(byte(c.r), byte(c.g), byte(c.b)));
        self.labels.push(label);
    }

    fn archetype(self) -> rerun::Boxes3D {
        rerun::Boxes3D::from_centers_and_half_sizes(self.centers, self.half_sizes)
            .with_quaternions(self.rotations)
            .with_colors(self.colors)
            .with_labels(self.labels)
    }
}

/// Blue at the ground to yellow at 4 m.
fn height_color(z_m: f32) -> rerun::Color {
    let u = (z_m / 4.0).clamp(0.0, 1.0);
    let lerp = |a: f32, b: f32| (a + (b - a) * u).round() as u8;
    rerun::Color::from_rgb(lerp(40.0, 255.0), lerp(90.0, 220.0), lerp(255.0, 40.0))
}

/// The profile and its physics vector as a document.
fn physics_markdown(v: &mv::VehiclePhysics) -> String {
    use std::fmt::Write;
    let mut md = format!(
        "# {} ({})\n\nrole: {}\n\n## Physics vector (raw, {} dimensions: {} torque points, {} gear slots)\n\n\
         | # | dimension | value | mask |\n|---|---|---|---|\n",
        v.name,
        v.id,
        v.role,
        v.physics_vector.len(),
        v.torque_points,
        v.gear_slots
    );
    for (i, value) in v.physics_vector.iter().enumerate() {
        let name = v.dimension_names.get(i).map_or("?", String::as_str);
        let mask = v.physics_mask.get(i).copied().unwrap_or(0);
        let _ = writeln!(md, "| {i} | {name} | {value:.4} | {mask} |");
    }
    let _ = write!(md, "\n## Profile\n\n```toml\n{}\n```\n", v.profile_toml);
    md
}
