//! Reads one episode file into what the samples need: 20 Hz ego poses, speeds and controls,
//! the 4 Hz sensor frames (JPEG, BEV, optionally depth and semantics), route targets, the
//! physics message and the summary. Any corrupt, truncated or foreign file is an error that
//! names the file and what is wrong; nothing panics.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mvdata_schemas::bev::{BEV_CELLS, BEV_CHANNELS};
use mvdata_schemas::privileged::PrivilegedFields;
use mvdata_schemas::proto::mv;
use mvdata_schemas::topics::Topic;

use crate::decode::{self, Message, Missing, ReadError, require_at};

use crate::mcap_io::Source;

/// Why an episode file cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{}: {what}", path.display())]
pub struct EpisodeError {
    pub path: PathBuf,
    pub what: String,
}

/// The ego at one 20 Hz step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    pub time_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    pub speed_mps: f64,
}

/// The pose of an ego state message.
pub fn pose_of(s: &mv::EgoState) -> PoseSample {
    let p = s.position_world_m.unwrap_or_default();
    PoseSample {
        time_s: s.time_s,
        x_m: p.x,
        y_m: p.y,
        yaw_rad: s.yaw_rad,
        speed_mps: s.speed_mps,
    }
}

/// One 4 Hz sensor frame with the state at its time.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Index of the frame in the episode (time order, from 0).
    pub index: usize,
    pub time_s: f64,
    pub log_time_ns: u64,
    /// The front camera's JPEG (none in episodes recorded with `--no-camera`).
    pub rgb_jpeg: Option<Vec<u8>>,
    pub bev: Vec<u8>,
    pub depth: Option<Vec<u8>>,
    pub semantic: Option<Vec<u8>>,
    pub image_size: (u32, u32),
    pub target_point: [f32; 2],
    pub command: u32,
    pub speed_mps: f32,
    pub control: [f32; 3],
    /// The step's `/privileged` fields (episodes recorded before the topic have none).
    pub privileged: Option<PrivilegedFields>,
}

/// What to keep of the large optional images.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Wanted {
    pub depth: bool,
    pub semantic: bool,
}

/// One episode's content, read whole.
#[derive(Debug, Clone)]
pub struct EpisodeData {
    pub path: PathBuf,
    pub physics: mv::VehiclePhysics,
    pub summary: mv::EpisodeSummary,
    pub poses: Vec<PoseSample>,
    pub frames: Vec<Frame>,
}

/// What an episode holds besides its frames (known once it has been streamed to its end).
#[derive(Debug, Clone)]
pub struct EpisodeMeta {
    pub physics: mv::VehiclePhysics,
    pub summary: mv::EpisodeSummary,
    pub poses: Vec<PoseSample>,
    /// Sensor frames handed out.
    pub frames: usize,
}

/// The sensor data of a frame seen so far.
#[derive(Default)]
struct Partial {
    rgb: Option<Vec<u8>>,
    bev: Option<Vec<u8>>,
    depth: Option<Vec<u8>>,
    semantic: Option<Vec<u8>>,
    image_size: (u32, u32),
}

/// The state of a 20 Hz step seen so far.
#[derive(Default)]
struct Step {
    target: Option<([f32; 2], u32)>,
    control: Option<[f32; 3]>,
    speed_mps: Option<f32>,
    privileged: Option<mv::PrivilegedObservation>,
}

/// Receives each sensor frame with every pose read so far.
pub type FrameHandler<'a> = dyn FnMut(Frame, &[PoseSample]) -> Result<(), EpisodeError> + 'a;

/// Reads an episode from its bytes (`path` names it in errors).
pub fn read_episode_bytes(
    bytes: &[u8],
    path: &Path,
    wanted: Wanted,
) -> Result<EpisodeData, EpisodeError> {
    read_episode_from(bytes, path, wanted)
}

/// Reads an episode whole from a file or bytes (`path` names it in errors).
pub fn read_episode_from<S: Source + ?Sized>(
    source: &S,
    path: &Path,
    wanted: Wanted,
) -> Result<EpisodeData, EpisodeError> {
    let mut frames = Vec::new();
    let meta = stream_episode(source, path, wanted, f64::INFINITY, &mut |frame, _| {
        frames.push(frame);
        Ok(())
    })?;
    Ok(EpisodeData {
        path: path.to_owned(),
        physics: meta.physics,
        summary: meta.summary,
        poses: meta.poses,
        frames,
    })
}

/// Streams an episode: each sensor frame goes to `on_frame` (in time order) as soon as the
/// poses read reach more than `horizon_s` past it, or at the end of the file, so only the
/// frames of the last `horizon_s` are held in memory. Labels computed from the poses up to
/// `horizon_s` ahead are then the same as from the whole episode's poses.
pub fn stream_episode<S: Source + ?Sized>(
    source: &S,
    path: &Path,
    wanted: Wanted,
    horizon_s: f64,
    on_frame: &mut FrameHandler<'_>,
) -> Result<EpisodeMeta, EpisodeError> {
    let err = |what: String| EpisodeError {
        path: path.to_owned(),
        what,
    };
    let mut physics = None;
    let mut summary = None;
    let mut poses: Vec<PoseSample> = Vec::new();
    // Sensor frames and steps not handed out yet, by log time.
    let mut pending: BTreeMap<u64, Partial> = BTreeMap::new();
    let mut steps: BTreeMap<u64, Step> = BTreeMap::new();
    let mut handed_out = 0usize;
    let mut camera: Option<bool> = None;
    // Hands out the pending frames more than `horizon_s` before `now_s` (all for None).
    let mut flush = |pending: &mut BTreeMap<u64, Partial>,
                     steps: &mut BTreeMap<u64, Step>,
                     poses: &[PoseSample],
                     now_s: Option<f64>|
     -> Result<(), EpisodeError> {
        while let Some(entry) = pending.first_entry() {
            let t = *entry.key();
            let time_s = t as f64 * 1e-9;
            if now_s.is_some_and(|now_s| time_s + horizon_s >= now_s) {
                break;
            }
            let sensors = entry.remove();
            let step = steps.remove(&t).unwrap_or_default();
            // The steps before this frame belong to no frame.
            *steps = steps.split_off(&t);
            let frame = complete_frame(t, time_s, handed_out, sensors, step)
                .map_err(|e| err(mvdata_schemas::error_chain(&e)))?;
            // Every frame has the camera, or none does (recorded with `--no-camera`).
            let has_camera = frame.rgb_jpeg.is_some();
            if *camera.get_or_insert(has_camera) != has_camera {
                return Err(err(Missing {
                    topic: Topic::CameraRgb,
                    at_ns: Some(t),
                }
                .to_string()));
            }
            handed_out += 1;
            on_frame(frame, poses)?;
        }
        Ok(())
    };
    let mut handle = |t: u64, message: Message| -> Result<(), EpisodeError> {
        match message {
            Message::VehiclePhysics(m) => physics = Some(m),
            Message::EpisodeSummary(m) => summary = Some(m),
            Message::EgoState(s) => {
                let pose = pose_of(&s);
                if poses.last().is_some_and(|last| pose.time_s < last.time_s) {
                    return Err(err(format!(
                        "{} at {t} ns goes back in time ({} s after {} s)",
                        Topic::EgoState,
                        pose.time_s,
                        poses.last().map_or(0.0, |p| p.time_s)
                    )));
                }
                steps.entry(t).or_default().speed_mps = Some(pose.speed_mps as f32);
                poses.push(pose);
                // A frame is complete (every message of its time read) and its labels final
                // once a pose past its horizon is read; the margin covers rounding.
                flush(&mut pending, &mut steps, &poses, Some(pose.time_s - 1e-6))?;
            }
            Message::EgoControl(c) => {
                steps.entry(t).or_default().control =
                    Some([c.throttle as f32, c.steer as f32, c.brake as f32]);
            }
            Message::RouteTarget(r) => {
                let tp = r.target_point_ego_m.unwrap_or_default();
                steps.entry(t).or_default().target = Some(([tp.x as f32, tp.y as f32], r.command));
            }
            Message::Privileged(p) => steps.entry(t).or_default().privileged = Some(p),
            Message::CameraRgb(m) => pending.entry(t).or_default().rgb = Some(m.data.to_vec()),
            Message::LidarBev(m) => {
                if m.data.len() != BEV_CHANNELS * BEV_CELLS * BEV_CELLS
                    || m.cell_stride as usize != BEV_CHANNELS
                {
                    return Err(err(format!(
                        "{} at {t} ns is not a {BEV_CELLS} x {BEV_CELLS} x {BEV_CHANNELS} grid",
                        Topic::LidarBev
                    )));
                }
                pending.entry(t).or_default().bev = Some(channel_major(&m.data));
            }
            Message::CameraDepth(m) => {
                let entry = pending.entry(t).or_default();
                entry.image_size = (m.width, m.height);
                entry.depth = Some(m.data.to_vec());
            }
            Message::CameraSemantic(m) => {
                let entry = pending.entry(t).or_default();
                entry.image_size = (m.width, m.height);
                entry.semantic = Some(m.data.to_vec());
            }
            _ => {}
        }
        Ok(())
    };
    let mut wanted_topics = vec![
        Topic::VehiclePhysics,
        Topic::EpisodeSummary,
        Topic::EgoState,
        Topic::EgoControl,
        Topic::RouteTarget,
        Topic::Privileged,
        Topic::CameraRgb,
        Topic::LidarBev,
    ];
    if wanted.depth {
        wanted_topics.push(Topic::CameraDepth);
    }
    if wanted.semantic {
        wanted_topics.push(Topic::CameraSemantic);
    }
    decode::for_each_of(source, &wanted_topics, &mut handle).map_err(|e| match e {
        ReadError::Mcap(e) => err(e.0),
        ReadError::Decode(e) => err(mvdata_schemas::error_chain(&e)),
        ReadError::Handler(e) => e,
    })?;
    let missing = |e: Missing| err(e.to_string());
    let physics = decode::require(physics, Topic::VehiclePhysics).map_err(missing)?;
    let summary = decode::require(summary, Topic::EpisodeSummary).map_err(missing)?;
    if poses.is_empty() {
        return Err(missing(Missing {
            topic: Topic::EgoState,
            at_ns: None,
        }));
    }
    // The last frames: their horizons run past the last pose.
    flush(&mut pending, &mut steps, &poses, None)?;
    if handed_out == 0 {
        return Err(err("the episode has no sensor frames".into()));
    }
    Ok(EpisodeMeta {
        physics,
        summary,
        poses,
        frames: handed_out,
    })
}

/// Interleaved (below, above) grid cells -> channel-major [2][cells]: every below value, then
/// every above value. Eight cells at a time in two u64 (3x the speed of a byte loop).
fn channel_major(cells: &[u8]) -> Vec<u8> {
    // The even bytes of `x`, packed into its low 4 bytes.
    fn even_bytes(x: u64) -> u64 {
        let x = x & 0x00FF_00FF_00FF_00FF;
        let x = (x | x >> 8) & 0x0000_FFFF_0000_FFFF;
        (x | x >> 16) & 0xFFFF_FFFF
    }
    let n = cells.len() / 2;
    let mut out = vec![0u8; 2 * n];
    let (below, above) = out.split_at_mut(n);
    let whole = n / 8 * 8;
    let eight = cells[..2 * whole].chunks_exact(16);
    for ((c, b), a) in eight
        .zip(below.chunks_exact_mut(8))
        .zip(above.chunks_exact_mut(8))
    {
        let lo = u64::from_le_bytes(c[..8].try_into().expect("8 bytes"));
        let hi = u64::from_le_bytes(c[8..].try_into().expect("8 bytes"));
        b.copy_from_slice(&(even_bytes(lo) | even_bytes(hi) << 32).to_le_bytes());
        a.copy_from_slice(&(even_bytes(lo >> 8) | even_bytes(hi >> 8) << 32).to_le_bytes());
    }
    for i in whole..n {
        below[i] = cells[2 * i];
        above[i] = cells[2 * i + 1];
    }
    out
}

/// The frame at `t` ns from its parts, or what is missing.
fn complete_frame(
    t: u64,
    time_s: f64,
    index: usize,
    sensors: Partial,
    step: Step,
) -> Result<Frame, Missing> {
    let rgb_jpeg = sensors.rgb;
    let bev = require_at(sensors.bev, Topic::LidarBev, t)?;
    let (target_point, command) = require_at(step.target, Topic::RouteTarget, t)?;
    Ok(Frame {
        index,
        time_s,
        log_time_ns: t,
        rgb_jpeg,
        bev,
        depth: sensors.depth,
        semantic: sensors.semantic,
        image_size: sensors.image_size,
        target_point,
        command,
        speed_mps: require_at(step.speed_mps, Topic::EgoState, t)?,
        control: require_at(step.control, Topic::EgoControl, t)?,
        privileged: step.privileged.as_ref().map(PrivilegedFields::of),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::labels::{LabelConfig, waypoints};

    #[test]
    fn a_streamed_frame_comes_after_the_poses_of_its_horizon_with_the_whole_episodes_labels() {
        let bytes = crate::fixture::episode_bytes("vehicle.lincoln.mkz_2017", &Default::default());
        let path = Path::new("e.mcap");
        let whole = read_episode_bytes(&bytes, path, Wanted::default()).unwrap();
        let last_pose_s = whole.poses.last().unwrap().time_s;
        let labels = LabelConfig::default();
        let horizon_s = labels.pred_len as f64 * labels.wp_interval_s;
        let mut streamed = Vec::new();
        let meta = stream_episode(
            &bytes[..],
            path,
            Wanted::default(),
            horizon_s,
            &mut |f, poses| {
                let newest_s = poses.last().unwrap().time_s;
                // Handed out as soon as a pose past the horizon is read, or at the end.
                assert!(newest_s > f.time_s + horizon_s || newest_s == last_pose_s);
                assert!(newest_s < f.time_s + horizon_s + 0.051 || newest_s == last_pose_s);
                let wps = waypoints(poses, f.time_s, &labels);
                streamed.push((f, wps));
                Ok(())
            },
        )
        .unwrap();
        assert_eq!(meta.frames, 40);
        assert_eq!(streamed.len(), whole.frames.len());
        for (k, ((frame, wps), full)) in streamed.iter().zip(&whole.frames).enumerate() {
            assert_eq!(frame, full);
            assert_eq!(frame.index, k);
            assert_eq!(
                *wps,
                waypoints(&whole.poses, full.time_s, &labels),
                "frame {k}"
            );
        }
        // 5 m/s straight ahead: 1.25 m per 0.25 s; no labels once the horizon passes the end.
        let first = streamed[0].1.as_ref().unwrap();
        assert!((first[7][0] - 10.0).abs() < 1e-4 && first[7][1].abs() < 1e-4);
        assert!(streamed.last().unwrap().1.is_none());
    }

    #[test]
    fn channel_major_puts_every_below_value_before_every_above_value() {
        for cells in [0usize, 1, 7, 8, 9, 65536] {
            let interleaved: Vec<u8> = (0..2 * cells)
                .map(|i| (i as u32).wrapping_mul(2_654_435_761).rotate_left(7) as u8)
                .collect();
            let out = channel_major(&interleaved);
            assert_eq!(out.len(), 2 * cells);
            for i in 0..cells {
                assert_eq!(out[i], interleaved[2 * i], "below {i} of {cells}");
                assert_eq!(
                    out[cells + i],
                    interleaved[2 * i + 1],
                    "above {i} of {cells}"
                );
            }
        }
    }
}
