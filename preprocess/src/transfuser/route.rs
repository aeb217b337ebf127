//! One episode as a TransFuser++ route folder: `rgb/`, `semantics/`, `depth/`, `lidar/`,
//! `measurements/`, `boxes/` per 4 Hz frame (`%04d`), and `results.json.gz`.
//!
//! Two passes over the file: the 20 Hz state, plan, targets, actors and the camera JPEGs first
//! (the light chunks), then the depth, semantic and point-cloud chunks one frame at a time, so
//! memory stays at one frame whatever the episode's length.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use mvdata_schemas::carla::depth_linear_u8;
use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::mv;
use mvdata_schemas::topics::Topic;

use super::carla;
use super::files::{write_gray_png, write_json_gz, write_laz};
use crate::decode::{self, DecodeError, Message, Missing, ReadError, require, require_at};
use crate::mcap_io::{FileSource, McapError};

/// Why an episode cannot be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("cannot read")]
    Read(#[source] std::io::Error),
    #[error("{}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The MCAP container is corrupt, truncated or not MCAP.
    #[error(transparent)]
    Mcap(#[from] McapError),
    #[error(transparent)]
    Decode(#[from] DecodeError),
    #[error(transparent)]
    Missing(#[from] Missing),
    /// A LiDAR message whose points do not decode.
    #[error("{topic} at {time_ns} ns")]
    Points {
        topic: Topic,
        time_ns: u64,
        #[source]
        source: decode::CloudError,
    },
    /// The messages are there but do not fit together.
    #[error("{0}")]
    Content(String),
}

impl From<ReadError<ExportError>> for ExportError {
    fn from(e: ReadError<ExportError>) -> ExportError {
        match e {
            ReadError::Mcap(e) => ExportError::Mcap(e),
            ReadError::Decode(e) => ExportError::Decode(e),
            ReadError::Handler(e) => e,
        }
    }
}

/// The error of writing `path`.
fn write_error(path: &Path) -> impl FnOnce(std::io::Error) -> ExportError + '_ {
    move |source| ExportError::Write {
        path: path.to_owned(),
        source,
    }
}

/// Boxes of actors this close to the ego are exported (TransFuser++: 40 m).
pub const BOX_RANGE_M: f64 = 40.0;

/// What one route folder got.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RouteExport {
    pub frames: usize,
    pub lidar_points: u64,
    pub physics: Option<mv::VehiclePhysics>,
    /// The episode had an augmented camera (else the front camera stands in for it).
    pub augmented_camera: bool,
}

/// Pass 1's topics.
const LIGHT_TOPICS: [Topic; 10] = [
    Topic::VehiclePhysics,
    Topic::EpisodeSummary,
    Topic::EgoState,
    Topic::EgoControl,
    Topic::ExpertPlan,
    Topic::RouteTarget,
    Topic::TrafficLights,
    Topic::SceneActors,
    Topic::CameraRgb,
    Topic::Infractions,
];
/// Per-frame topics, read once every frame's time is known (pass 2).
const FRAME_TOPICS: [Topic; 9] = [
    Topic::CameraDepth,
    Topic::CameraSemantic,
    Topic::LidarPoints,
    Topic::CameraAugRgb,
    Topic::CameraAugDepth,
    Topic::CameraAugSemantic,
    Topic::CameraAugShift,
    Topic::BevSemantic,
    Topic::BevSemanticAug,
];
/// What each frame must have from pass 2.
const REQUIRED: [(Topic, &str); 4] = [
    (Topic::CameraDepth, "depth image"),
    (Topic::CameraSemantic, "semantic image"),
    (Topic::LidarPoints, "point cloud"),
    (
        Topic::BevSemantic,
        "BEV semantic label (episodes recorded before it cannot be exported)",
    ),
];
/// The augmented camera's topics (all or none per episode: without them the front camera's
/// files and the ego's BEV label stand in, unshifted).
const AUGMENTED: [Topic; 5] = [
    Topic::CameraAugRgb,
    Topic::CameraAugDepth,
    Topic::CameraAugSemantic,
    Topic::CameraAugShift,
    Topic::BevSemanticAug,
];

/// A per-frame topic's index in `FRAME_TOPICS` (for the per-frame bookkeeping).
fn slot_of(topic: Topic) -> Option<usize> {
    FRAME_TOPICS.iter().position(|x| *x == topic)
}

/// The sub-folders of a route folder.
const FOLDERS: [&str; 11] = [
    "rgb",
    "rgb_augmented",
    "semantics",
    "semantics_augmented",
    "depth",
    "depth_augmented",
    "bev_semantics",
    "bev_semantics_augmented",
    "lidar",
    "measurements",
    "boxes",
];

/// The 20 Hz messages of one step.
#[derive(Default)]
struct Step {
    state: Option<mv::EgoState>,
    control: Option<mv::EgoControl>,
    plan: Option<mv::ExpertPlan>,
    target: Option<mv::RouteTarget>,
    lights: Option<mv::TrafficLights>,
}

/// Everything but the heavy sensor payloads.
#[derive(Default)]
struct Light {
    physics: Option<mv::VehiclePhysics>,
    summary: Option<mv::EpisodeSummary>,
    steps: BTreeMap<u64, Step>,
    actors: BTreeMap<u64, fg::SceneUpdate>,
    /// Sensor frame log times, in order: frame k is `frames[k]`.
    frames: Vec<u64>,
    /// The augmented camera's shift per frame (none: no augmented camera recorded).
    shifts: Vec<Option<mv::CameraShift>>,
    infractions: Vec<mv::Infraction>,
}

/// Writes the route folder `dir` (created) from the episode at `path`.
pub fn export_route(path: &Path, dir: &Path) -> Result<RouteExport, ExportError> {
    // Read chunk by chunk: an episode is never held in memory whole.
    let source = FileSource::open(path).map_err(ExportError::Read)?;
    for sub in FOLDERS {
        let sub = dir.join(sub);
        std::fs::create_dir_all(&sub).map_err(write_error(&sub))?;
    }
    let mut light = read_light(&source, dir)?;
    let physics = require(light.physics.clone(), Topic::VehiclePhysics)?;
    let summary = require(light.summary.clone(), Topic::EpisodeSummary)?;
    if light.frames.is_empty() {
        return Err(ExportError::Content(format!(
            "the episode has no camera frames ({}; an episode recorded with --no-camera cannot be exported: the TransFuser++ layout needs the camera)",
            Topic::CameraRgb
        )));
    }
    let frame_of: BTreeMap<u64, usize> = light
        .frames
        .iter()
        .enumerate()
        .map(|(k, t)| (*t, k))
        .collect();
    let mut written = vec![[false; FRAME_TOPICS.len()]; light.frames.len()];
    let mut shifts = vec![None; light.frames.len()];
    let mut lidar_points = 0u64;
    let mut per_frame = |t: u64, message: Message| -> Result<(), ExportError> {
        let topic = message.topic();
        let k = *frame_of.get(&t).ok_or_else(|| {
            ExportError::Content(format!("{topic} at {t} ns has no camera frame"))
        })?;
        let file = |sub: &str, ext: &str| dir.join(sub).join(format!("{k:04}.{ext}"));
        let unexpected = || ExportError::Content(format!("unexpected topic {topic}"));
        let slot = slot_of(topic).ok_or_else(unexpected)?;
        match message {
            Message::CameraDepth(m) | Message::CameraAugDepth(m) => {
                let depth: Vec<u8> = m
                    .data
                    .chunks_exact(4)
                    .map(|b| depth_linear_u8(f32::from_le_bytes([b[0], b[1], b[2], b[3]])))
                    .collect();
                let sub = if topic == Topic::CameraDepth {
                    "depth"
                } else {
                    "depth_augmented"
                };
                let p = file(sub, "png");
                check_size(&m, depth.len(), topic)?;
                write_gray_png(&p, m.width, m.height, &depth).map_err(write_error(&p))?;
            }
            Message::CameraSemantic(m) | Message::CameraAugSemantic(m) => {
                check_size(&m, m.data.len(), topic)?;
                let sub = if topic == Topic::CameraSemantic {
                    "semantics"
                } else {
                    "semantics_augmented"
                };
                let p = file(sub, "png");
                write_gray_png(&p, m.width, m.height, &m.data).map_err(write_error(&p))?;
            }
            Message::CameraAugRgb(image) => {
                let p = file("rgb_augmented", "jpg");
                std::fs::write(&p, &image.data).map_err(write_error(&p))?;
            }
            Message::CameraAugShift(shift) => shifts[k] = Some(shift),
            Message::BevSemantic(grid) | Message::BevSemanticAug(grid) => {
                let cells = grid.column_count as usize;
                if grid.cell_stride != 1 || grid.data.len() != cells * cells {
                    return Err(ExportError::Content(format!(
                        "{topic} at {t} ns: {} bytes for a {cells} x {cells} grid of one byte",
                        grid.data.len()
                    )));
                }
                let sub = if topic == Topic::BevSemantic {
                    "bev_semantics"
                } else {
                    "bev_semantics_augmented"
                };
                let p = file(sub, "png");
                write_gray_png(&p, cells as u32, cells as u32, &grid.data)
                    .map_err(write_error(&p))?;
            }
            Message::LidarPoints(cloud) => {
                let points = decode::cloud_xyz(&cloud).map_err(|source| ExportError::Points {
                    topic,
                    time_ns: t,
                    source,
                })?;
                lidar_points += points.len() as u64;
                let carla_points: Vec<[f64; 3]> = points
                    .iter()
                    .map(|p| {
                        let [x, y] = carla::point(f64::from(p[0]), f64::from(p[1]));
                        [x, y, f64::from(p[2])]
                    })
                    .collect();
                let p = file("lidar", "laz");
                write_laz(&p, &carla_points).map_err(write_error(&p))?;
                let boxes = frame_boxes(&light, &physics, t, &points)?;
                let p = file("boxes", "json.gz");
                write_json_gz(&p, &boxes).map_err(write_error(&p))?;
            }
            _ => return Err(unexpected()),
        }
        written[k][slot] = true;
        Ok(())
    };
    decode::for_each_of(&source, &FRAME_TOPICS, &mut per_frame)?;
    for (k, done) in written.iter().enumerate() {
        for (topic, what) in REQUIRED {
            if slot_of(topic).is_none_or(|slot| !done[slot]) {
                return Err(ExportError::Content(format!(
                    "sensor frame {k} has no {what} on {topic}"
                )));
            }
        }
    }
    let augmented_frames = written
        .iter()
        .filter(|done| {
            AUGMENTED
                .iter()
                .all(|topic| slot_of(*topic).is_some_and(|slot| done[slot]))
        })
        .count();
    if augmented_frames == 0 {
        // No augmented camera was recorded: the front camera stands in, unshifted.
        for k in 0..light.frames.len() {
            for (from, to, ext) in [
                ("rgb", "rgb_augmented", "jpg"),
                ("semantics", "semantics_augmented", "png"),
                ("depth", "depth_augmented", "png"),
                ("bev_semantics", "bev_semantics_augmented", "png"),
            ] {
                let (a, b) = (
                    dir.join(from).join(format!("{k:04}.{ext}")),
                    dir.join(to).join(format!("{k:04}.{ext}")),
                );
                std::fs::copy(&a, &b).map_err(write_error(&b))?;
            }
        }
    } else if augmented_frames != light.frames.len() {
        return Err(ExportError::Content(format!(
            "the augmented camera is in {augmented_frames} of {} sensor frames",
            light.frames.len()
        )));
    }
    light.shifts = shifts;
    for (k, t) in light.frames.iter().enumerate() {
        let m = measurement(&light, *t, light.shifts[k].as_ref())?;
        let p = dir.join("measurements").join(format!("{k:04}.json.gz"));
        write_json_gz(&p, &m).map_err(write_error(&p))?;
    }
    let p = dir.join("results.json.gz");
    write_json_gz(&p, &results(&summary, &light.infractions)).map_err(write_error(&p))?;
    Ok(RouteExport {
        frames: light.frames.len(),
        lidar_points,
        physics: Some(physics),
        augmented_camera: augmented_frames > 0,
    })
}

fn check_size(m: &fg::RawImage, pixels: usize, topic: Topic) -> Result<(), ExportError> {
    if pixels != (m.width as usize) * (m.height as usize) {
        return Err(ExportError::Content(format!(
            "{topic}: {pixels} pixels for a {} x {} image",
            m.width, m.height
        )));
    }
    Ok(())
}

/// Pass 1: state, plan, targets, actors; the camera JPEGs are written as they come.
fn read_light(source: &FileSource, dir: &Path) -> Result<Light, ExportError> {
    let mut light = Light::default();
    let mut handle = |t: u64, message: Message| -> Result<(), ExportError> {
        match message {
            Message::VehiclePhysics(m) => light.physics = Some(m),
            Message::EpisodeSummary(m) => light.summary = Some(m),
            Message::EgoState(m) => light.steps.entry(t).or_default().state = Some(m),
            Message::EgoControl(m) => light.steps.entry(t).or_default().control = Some(m),
            Message::ExpertPlan(m) => light.steps.entry(t).or_default().plan = Some(m),
            Message::RouteTarget(m) => light.steps.entry(t).or_default().target = Some(m),
            Message::TrafficLights(m) => light.steps.entry(t).or_default().lights = Some(m),
            Message::SceneActors(m) => {
                light.actors.insert(t, m);
            }
            Message::Infraction(m) => light.infractions.push(m),
            Message::CameraRgb(image) => {
                let k = light.frames.len();
                if light.frames.last().is_some_and(|last| *last >= t) {
                    return Err(ExportError::Content(format!(
                        "camera frames out of order at {t} ns"
                    )));
                }
                light.frames.push(t);
                let p = dir.join("rgb").join(format!("{k:04}.jpg"));
                std::fs::write(&p, &image.data).map_err(write_error(&p))?;
            }
            other => {
                return Err(ExportError::Content(format!(
                    "unexpected topic {}",
                    other.topic()
                )));
            }
        }
        Ok(())
    };
    decode::for_each_of(source, &LIGHT_TOPICS, &mut handle)?;
    Ok(light)
}

fn step_at(light: &Light, t: u64) -> Result<(&Step, &mv::EgoState), ExportError> {
    let step = light
        .steps
        .get(&t)
        .ok_or_else(|| ExportError::Content(format!("no 20 Hz messages at the frame at {t} ns")))?;
    let state = require_at(step.state.as_ref(), Topic::EgoState, t)?;
    Ok((step, state))
}

fn vec2(v: Option<&mv::Vec2>) -> [f64; 2] {
    let v = v.copied().unwrap_or_default();
    carla::point(v.x, v.y)
}

/// One frame's `measurements/NNNN.json.gz` (docs/transfuser-export.md lists every field).
fn measurement(
    light: &Light,
    t: u64,
    shift: Option<&mv::CameraShift>,
) -> Result<Value, ExportError> {
    let (step, s) = step_at(light, t)?;
    let plan = require_at(step.plan.as_ref(), Topic::ExpertPlan, t)?;
    let target = require_at(step.target.as_ref(), Topic::RouteTarget, t)?;
    let control = require_at(step.control.as_ref(), Topic::EgoControl, t)?;
    let p = s.position_world_m.unwrap_or_default();
    let aim = vec2(plan.aim_point_ego_m.as_ref());
    let (target_speed, brake) = carla::target_speed_and_brake(plan.target_speed_mps);
    // CARLA's y points right and its yaw turns clockwise: both change sign.
    let (translation, rotation_deg) =
        shift.map_or((0.0, 0.0), |a| (-a.left_m, -a.yaw_rad.to_degrees()));
    Ok(json!({
        "pos_global": carla::point(p.x, p.y),
        "theta": carla::yaw(s.yaw_rad),
        "speed": s.speed_mps,
        "target_speed": target_speed,
        "target_point": vec2(target.target_point_ego_m.as_ref()),
        "target_point_next": vec2(target.target_point_next_ego_m.as_ref()),
        "command": target.command,
        "next_command": target.next_command,
        "aim_wp": aim,
        "route": target.route_ego_m.iter().map(|q| carla::point(q.x, q.y)).collect::<Vec<_>>(),
        "steer": -control.steer,
        "throttle": control.throttle,
        "brake": brake,
        "junction": plan.in_junction || s.in_junction,
        "vehicle_hazard": plan.vehicle_hazard,
        "light_hazard": plan.light_hazard,
        "walker_hazard": plan.walker_hazard,
        "stop_sign_hazard": false,
        "stop_sign_close": false,
        "walker_close": false,
        "angle": aim[1].atan2(aim[0]).to_degrees() / 90.0,
        "ego_matrix": carla::matrix(p.x, p.y, 0.0, s.yaw_rad),
        "augmentation_translation": translation,
        "augmentation_rotation": rotation_deg,
        "target_speed_mps": plan.target_speed_mps,
        "brake_pedal": control.brake,
        "time_s": s.time_s,
        "speed_limit": s.speed_limit_mps,
        "gear": s.gear,
        "engine_rpm": s.engine_rpm,
    }))
}

/// One frame's `boxes/NNNN.json.gz`: the ego, then vehicles and traffic lights within 40 m,
/// in the ego's CARLA frame; `num_points` counts the LiDAR points inside each vehicle's box.
fn frame_boxes(
    light: &Light,
    physics: &mv::VehiclePhysics,
    t: u64,
    points: &[[f32; 3]],
) -> Result<Vec<Value>, ExportError> {
    let (step, s) = step_at(light, t)?;
    let p0 = s.position_world_m.unwrap_or_default();
    let (sin0, cos0) = s.yaw_rad.sin_cos();
    // World -> our ego frame.
    let to_ego = |x: f64, y: f64| {
        let (dx, dy) = (x - p0.x, y - p0.y);
        (cos0 * dx + sin0 * dy, -sin0 * dx + cos0 * dy)
    };
    let mut boxes = vec![json!({
        "class": "ego_car",
        "extent": [physics.length_m / 2.0, physics.width_m / 2.0, physics.height_m / 2.0],
        "position": [0.0, 0.0, physics.height_m / 2.0],
        "yaw": 0.0,
        "num_points": -1,
        "distance": -1,
        "speed": s.speed_mps,
        "brake": step.control.as_ref().map_or(0.0, |c| c.brake),
        "id": physics.id,
        "matrix": carla::matrix(p0.x, p0.y, 0.0, s.yaw_rad),
    })];
    let Some(update) = light.actors.get(&t) else {
        return Ok(boxes);
    };
    for entity in &update.entities {
        let Some(cube) = entity.cubes.first() else {
            continue;
        };
        let pose = cube.pose.unwrap_or_default();
        let c = pose.position.unwrap_or_default();
        let q = pose.orientation.unwrap_or_default();
        let size = cube.size.unwrap_or_default();
        let yaw_world = 2.0 * q.z.atan2(q.w);
        let (ex, ey) = to_ego(c.x, c.y);
        let distance = ex.hypot(ey);
        if distance > BOX_RANGE_M {
            continue;
        }
        let meta = |key: &str| {
            entity
                .metadata
                .iter()
                .find(|kv| kv.key == key)
                .map(|kv| kv.value.as_str())
        };
        let [px, py] = carla::point(ex, ey);
        let rel_yaw = carla::normalize_angle(carla::yaw(yaw_world - s.yaw_rad));
        match (meta("kind"), meta("state")) {
            // A signalised lane's stop line: TransFuser++'s traffic-light box, on the lane.
            (Some("stop_line"), Some(state)) => {
                let index = entity
                    .id
                    .strip_prefix("stop:")
                    .and_then(|i| i.parse::<u64>().ok())
                    .ok_or_else(|| {
                        ExportError::Content(format!("stop line entity {:?} at {t} ns", entity.id))
                    })?;
                boxes.push(json!({
                    "class": "traffic_light",
                    // Half depth along the lane, half of 0.9 of the lane's width across it
                    // (TransFuser++: 0.9 of the lane), 1 m up.
                    "extent": [size.x / 2.0, 0.9 * size.y / 2.0, 1.0],
                    "position": [px, py, 0.0],
                    "yaw": rel_yaw,
                    "distance": distance,
                    "state": carla::light_state(state),
                    "id": index,
                    "affects_ego": meta("affects_ego") == Some("true"),
                    "matrix": carla::matrix(c.x, c.y, 0.0, yaw_world),
                    "tls": meta("tls").unwrap_or_default(),
                    "lane": meta("lane").unwrap_or_default(),
                }));
            }
            // A lamp (drawn in the camera and LiDAR; TransFuser++ labels the stop line).
            (_, Some(_)) => {}
            _ => {
                let extent = [size.x / 2.0, size.y / 2.0, size.z / 2.0];
                let inside = count_inside(points, (ex, ey), yaw_world - s.yaw_rad, extent, c.z);
                // TransFuser++'s classes: its walkers, and its cars for every vehicle.
                let class = match meta("kind") {
                    Some("pedestrian") => "walker",
                    _ => "car",
                };
                boxes.push(json!({
                    "class": class,
                    "extent": extent,
                    "position": [px, py, c.z],
                    "yaw": rel_yaw,
                    "num_points": inside,
                    "distance": distance,
                    "speed": meta("speed_mps").and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0),
                    "brake": if meta("braking") == Some("1") { 1.0 } else { 0.0 },
                    "id": entity.id,
                    "type_id": meta("type").unwrap_or_default(),
                    "matrix": carla::matrix(c.x, c.y, c.z - size.z / 2.0, yaw_world),
                }));
            }
        }
    }
    Ok(boxes)
}

/// LiDAR points (our ego frame) inside a box centred at `centre` (ego frame, z `centre_z`)
/// turned by `yaw` relative to the ego, with half extents `extent`.
fn count_inside(
    points: &[[f32; 3]],
    centre: (f64, f64),
    yaw: f64,
    extent: [f64; 3],
    centre_z: f64,
) -> u64 {
    let (s, c) = yaw.sin_cos();
    points
        .iter()
        .filter(|p| {
            let (dx, dy) = (f64::from(p[0]) - centre.0, f64::from(p[1]) - centre.1);
            let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
            lx.abs() <= extent[0]
                && ly.abs() <= extent[1]
                && (f64::from(p[2]) - centre_z).abs() <= extent[2]
        })
        .count() as u64
}

/// `results.json.gz` in the leaderboard's route-record shape.
fn results(summary: &mv::EpisodeSummary, infractions: &[mv::Infraction]) -> Value {
    let mut lists: BTreeMap<&str, Vec<String>> = [
        "collisions_layout",
        "collisions_pedestrian",
        "collisions_vehicle",
        "red_light",
        "stop_infraction",
        "outside_route_lanes",
        "min_speed_infractions",
        "yield_emergency_vehicle_infractions",
        "scenario_timeouts",
        "route_dev",
        "vehicle_blocked",
        "route_timeout",
    ]
    .into_iter()
    .map(|k| (k, Vec::new()))
    .collect();
    for i in infractions {
        let key = match i.kind.as_str() {
            "collision_vehicle" => "collisions_vehicle",
            "collision_static" => "collisions_layout",
            "collision_pedestrian" => "collisions_pedestrian",
            "red_light" => "red_light",
            "stop_sign" => "stop_infraction",
            "route_deviation" => "route_dev",
            "blocked" => "vehicle_blocked",
            "route_timeout" => "route_timeout",
            _ => continue,
        };
        let p = i.position_world_m.unwrap_or_default();
        let [x, y] = carla::point(p.x, p.y);
        let other = if i.other.is_empty() {
            String::new()
        } else {
            format!(" with {}", i.other)
        };
        if let Some(list) = lists.get_mut(key) {
            list.push(format!(
                "{}{other} at (x={x:.1}, y={y:.1}), t={:.2} s",
                i.kind, i.time_s
            ));
        }
    }
    if summary.outside_lane_pct > 0.0
        && let Some(list) = lists.get_mut("outside_route_lanes")
    {
        list.push(format!(
            "Agent went outside its route lanes for about {:.2}% of the completed route",
            summary.outside_lane_pct
        ));
    }
    let status = match summary.end.as_str() {
        "completed" => "Completed",
        "route_deviation" => "Failed - Agent deviated from the route",
        "blocked" => "Failed - Agent got blocked",
        "route_timeout" => "Failed - Agent timed out",
        _ => "Failed",
    };
    json!({
        "route_id": summary.episode,
        "status": status,
        "num_infractions": infractions.len(),
        "infractions": lists,
        "scores": {
            "score_route": summary.route_completion,
            "score_penalty": summary.infraction_penalty,
            "score_composed": summary.driving_score,
        },
        "meta": {
            "route_length": summary.route_length_m,
            "duration_game": summary.duration_s,
            "vehicle": summary.vehicle,
            "town": summary.town,
            "seed": summary.seed,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_inside_a_turned_box() {
        // A 4 x 2 x 1.5 m car 10 m ahead, turned 90 degrees: it spans x 9..11, y -2..2.
        let extent = [2.0, 1.0, 0.75];
        let yaw = std::f64::consts::FRAC_PI_2;
        let points = [
            [10.0, 1.9, 0.5], // inside (along the car's length)
            [10.9, 0.0, 1.4], // inside
            [11.2, 0.0, 0.5], // outside: beyond the half width
            [10.0, 0.0, 1.6], // outside: above the roof
            [0.0, 0.0, 0.5],  // far away
        ];
        assert_eq!(count_inside(&points, (10.0, 0.0), yaw, extent, 0.75), 2);
    }

    /// A step at `t` with the ego at the origin heading +x, and a scene of the given entities.
    fn light_with(t: u64, entities: Vec<fg::SceneEntity>) -> Light {
        let mut light = Light::default();
        light.steps.entry(t).or_default().state = Some(mv::EgoState {
            position_world_m: Some(mv::Vec2 { x: 0.0, y: 0.0 }),
            ..Default::default()
        });
        light.actors.insert(
            t,
            fg::SceneUpdate {
                deletions: Vec::new(),
                entities,
            },
        );
        light
    }

    fn entity(id: &str, x: f64, y: f64, meta: &[(&str, &str)], size: [f64; 3]) -> fg::SceneEntity {
        fg::SceneEntity {
            id: id.into(),
            metadata: meta
                .iter()
                .map(|(k, v)| fg::KeyValuePair {
                    key: (*k).into(),
                    value: (*v).into(),
                })
                .collect(),
            cubes: vec![fg::CubePrimitive {
                pose: Some(fg::Pose {
                    position: Some(fg::Vector3 { x, y, z: 0.01 }),
                    orientation: Some(fg::Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 1.0,
                    }),
                }),
                size: Some(fg::Vector3 {
                    x: size[0],
                    y: size[1],
                    z: size[2],
                }),
                color: None,
            }],
            ..Default::default()
        }
    }

    #[test]
    fn stop_lines_become_their_traffic_light_boxes_and_lamps_do_not() {
        let stop = |id: &str, y: f64, state: &str, affects: &str| {
            entity(
                id,
                20.0,
                y,
                &[
                    ("kind", "stop_line"),
                    ("state", state),
                    ("tls", "J"),
                    ("lane", "south_0"),
                    ("affects_ego", affects),
                ],
                [1.5, 3.5, 0.02],
            )
        };
        let light = light_with(
            7,
            vec![
                stop("stop:12", -1.75, "red_yellow", "true"),
                stop("stop:13", 8.0, "green", "false"),
                // A lamp 4 m up: drawn, not labelled.
                entity("tls:J#0", 21.0, -4.0, &[("state", "red")], [0.4, 0.4, 1.0]),
                entity(
                    "veh1",
                    10.0,
                    0.0,
                    &[("type", "car"), ("speed_mps", "3.5"), ("braking", "1")],
                    [4.0, 2.0, 1.5],
                ),
            ],
        );
        let physics = mv::VehiclePhysics {
            id: "ego".into(),
            length_m: 4.0,
            width_m: 2.0,
            height_m: 1.5,
            ..Default::default()
        };
        let boxes = frame_boxes(&light, &physics, 7, &[]).unwrap();
        let lights: Vec<&Value> = boxes
            .iter()
            .filter(|b| b["class"] == "traffic_light")
            .collect();
        assert_eq!(lights.len(), 2, "{boxes:?}");
        let red = lights[0];
        // On the lane at the stop line, CARLA's frame (y mirrored), on the ground.
        assert_eq!(red["position"], serde_json::json!([20.0, 1.75, 0.0]));
        assert_eq!(red["state"], "Red");
        assert_eq!(red["id"], 12);
        assert_eq!(red["affects_ego"], true);
        assert_eq!(lights[1]["state"], "Green");
        assert_eq!(lights[1]["affects_ego"], false);
        let car = boxes.iter().find(|b| b["class"] == "car").unwrap();
        assert_eq!(car["brake"], 1.0);
        assert_eq!(car["speed"], 3.5);
        // carla_garage keeps boxes with -4 < z < 4 m: the stop line is there, the lamp was not.
        let z = red["position"][2].as_f64().unwrap();
        assert!(z > -4.0 && z < 4.0);
    }

    #[test]
    fn results_map_infractions_to_leaderboard_keys() {
        let summary = mv::EpisodeSummary {
            episode: "e".into(),
            end: "completed".into(),
            route_completion: 100.0,
            infraction_penalty: 0.6,
            driving_score: 60.0,
            ..Default::default()
        };
        let r = results(
            &summary,
            &[mv::Infraction {
                kind: "collision_vehicle".into(),
                other: "veh7".into(),
                ..Default::default()
            }],
        );
        assert_eq!(r["scores"]["score_composed"], 60.0);
        assert_eq!(r["status"], "Completed");
        assert_eq!(r["num_infractions"], 1);
        assert_eq!(
            r["infractions"]["collisions_vehicle"]
                .as_array()
                .unwrap()
                .len(),
            1
        );
        assert_eq!(r["infractions"]["red_light"].as_array().unwrap().len(), 0);
    }
}
