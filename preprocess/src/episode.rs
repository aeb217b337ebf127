//! Reads one episode file into what the samples need: 20 Hz ego poses, speeds and controls,
//! the 4 Hz sensor frames (JPEG, BEV, optionally depth and semantics), route targets, the
//! physics message and the summary. Any corrupt, truncated or foreign file is an error that
//! names the file and what is wrong; nothing panics.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use prost::Message;

use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::mv;

pub use crate::mcap_io::{
    FileSource, MessageError, MessageHandler, Source, check_magic, for_each_message,
    for_each_message_of, precheck_chunks,
};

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

/// The pose of an `/ego/state` message.
pub fn decode_pose(data: &[u8]) -> Result<PoseSample, prost::DecodeError> {
    let s = mv::EgoState::decode(data)?;
    let p = s.position_world_m.unwrap_or_default();
    Ok(PoseSample {
        time_s: s.time_s,
        x_m: p.x,
        y_m: p.y,
        yaw_rad: s.yaw_rad,
        speed_mps: s.speed_mps,
    })
}

/// The x, y, z of each point of a cloud (f32 fields, found by name).
pub fn cloud_xyz(cloud: &fg::PointCloud) -> Result<Vec<[f32; 3]>, String> {
    let offset = |name: &str| {
        cloud
            .fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.offset as usize)
            .ok_or_else(|| format!("no field {name:?}"))
    };
    let (ox, oy, oz) = (offset("x")?, offset("y")?, offset("z")?);
    let stride = cloud.point_stride as usize;
    if stride < 12 || [ox, oy, oz].iter().any(|o| o + 4 > stride) {
        return Err(format!("bad point stride {stride}"));
    }
    let f = |p: &[u8], at: usize| f32::from_le_bytes([p[at], p[at + 1], p[at + 2], p[at + 3]]);
    Ok(cloud
        .data
        .chunks_exact(stride)
        .map(|p| [f(p, ox), f(p, oy), f(p, oz)])
        .collect())
}

/// One 4 Hz sensor frame with the state at its time.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub time_s: f64,
    pub log_time_ns: u64,
    pub rgb_jpeg: Vec<u8>,
    pub bev: Vec<u8>,
    pub depth: Option<Vec<u8>>,
    pub semantic: Option<Vec<u8>>,
    pub image_size: (u32, u32),
    pub target_point: [f32; 2],
    pub command: u32,
    pub speed_mps: f32,
    pub control: [f32; 3],
}

/// What to keep of the large optional images.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Wanted {
    pub depth: bool,
    pub semantic: bool,
}

/// One episode's content.
#[derive(Debug, Clone)]
pub struct EpisodeData {
    pub path: PathBuf,
    pub physics: mv::VehiclePhysics,
    pub summary: mv::EpisodeSummary,
    pub poses: Vec<PoseSample>,
    pub frames: Vec<Frame>,
}

#[derive(Default)]
struct Partial {
    rgb: Option<Vec<u8>>,
    bev: Option<Vec<u8>>,
    depth: Option<Vec<u8>>,
    semantic: Option<Vec<u8>>,
    image_size: (u32, u32),
}

/// Reads an episode file (only the chunks of the topics a sample needs).
pub fn read_episode(path: &Path, wanted: Wanted) -> Result<EpisodeData, EpisodeError> {
    let source = FileSource::open(path).map_err(|e| EpisodeError {
        path: path.to_owned(),
        what: format!("cannot read: {e}"),
    })?;
    read_episode_from(&source, path, wanted)
}

/// Reads an episode from its bytes (`path` names it in errors).
pub fn read_episode_bytes(
    bytes: &[u8],
    path: &Path,
    wanted: Wanted,
) -> Result<EpisodeData, EpisodeError> {
    read_episode_from(bytes, path, wanted)
}

/// Reads an episode from a file or bytes (`path` names it in errors).
pub fn read_episode_from<S: Source + ?Sized>(
    source: &S,
    path: &Path,
    wanted: Wanted,
) -> Result<EpisodeData, EpisodeError> {
    let err = |what: String| EpisodeError {
        path: path.to_owned(),
        what,
    };
    check_magic(source).map_err(err)?;
    let mut physics = None;
    let mut summary = None;
    let mut poses = Vec::new();
    let mut controls: BTreeMap<u64, [f32; 3]> = BTreeMap::new();
    let mut speeds: BTreeMap<u64, f32> = BTreeMap::new();
    let mut targets: BTreeMap<u64, ([f32; 2], u32)> = BTreeMap::new();
    let mut partial: BTreeMap<u64, Partial> = BTreeMap::new();
    let mut handle = |topic: &str, t: u64, data: &[u8]| -> Result<(), EpisodeError> {
        let decode_err = |e: prost::DecodeError| {
            err(format!("message on {topic} at {t} ns does not decode: {e}"))
        };
        match topic {
            "/vehicle/physics" => {
                physics = Some(mv::VehiclePhysics::decode(data).map_err(decode_err)?)
            }
            "/episode/summary" => {
                summary = Some(mv::EpisodeSummary::decode(data).map_err(decode_err)?)
            }
            "/ego/state" => {
                let pose = decode_pose(data).map_err(decode_err)?;
                speeds.insert(t, pose.speed_mps as f32);
                poses.push(pose);
            }
            "/ego/control" => {
                let c = mv::EgoControl::decode(data).map_err(decode_err)?;
                controls.insert(t, [c.throttle as f32, c.steer as f32, c.brake as f32]);
            }
            "/route/target" => {
                let r = mv::RouteTarget::decode(data).map_err(decode_err)?;
                let tp = r.target_point_ego_m.unwrap_or_default();
                targets.insert(t, ([tp.x as f32, tp.y as f32], r.command));
            }
            "/camera/front/rgb" => {
                let m = fg::CompressedImage::decode(data).map_err(decode_err)?;
                partial.entry(t).or_default().rgb = Some(m.data.to_vec());
            }
            "/lidar/bev" => {
                let m = fg::Grid::decode(data).map_err(decode_err)?;
                if m.data.len() != 2 * 256 * 256 || m.cell_stride != 2 {
                    return Err(err(format!(
                        "/lidar/bev at {t} ns is not a 256 x 256 x 2 grid"
                    )));
                }
                // Interleaved (below, above) cells -> channel-major [2][256][256].
                let mut bev = vec![0u8; m.data.len()];
                let n = 256 * 256;
                for (i, cell) in m.data.chunks_exact(2).enumerate() {
                    bev[i] = cell[0];
                    bev[n + i] = cell[1];
                }
                partial.entry(t).or_default().bev = Some(bev);
            }
            "/camera/front/depth" if wanted.depth => {
                let m = fg::RawImage::decode(data).map_err(decode_err)?;
                let entry = partial.entry(t).or_default();
                entry.image_size = (m.width, m.height);
                entry.depth = Some(m.data.to_vec());
            }
            "/camera/front/semantic" if wanted.semantic => {
                let m = fg::RawImage::decode(data).map_err(decode_err)?;
                let entry = partial.entry(t).or_default();
                entry.image_size = (m.width, m.height);
                entry.semantic = Some(m.data.to_vec());
            }
            _ => {}
        }
        Ok(())
    };
    let mut topics = vec![
        "/vehicle/physics",
        "/episode/summary",
        "/ego/state",
        "/ego/control",
        "/route/target",
        "/camera/front/rgb",
        "/lidar/bev",
    ];
    if wanted.depth {
        topics.push("/camera/front/depth");
    }
    if wanted.semantic {
        topics.push("/camera/front/semantic");
    }
    for_each_message_of(source, &topics, &mut handle).map_err(|e| match e {
        MessageError::Mcap(what) => err(what),
        MessageError::Handler(e) => e,
    })?;
    let physics = physics
        .ok_or_else(|| err("no /vehicle/physics message (not an mvcollect episode?)".into()))?;
    let summary =
        summary.ok_or_else(|| err("no /episode/summary message (unfinished episode?)".into()))?;
    if poses.is_empty() {
        return Err(err("no /ego/state messages".into()));
    }
    let mut frames = Vec::with_capacity(partial.len());
    for (t, p) in partial {
        let (Some(rgb), Some(bev)) = (p.rgb, p.bev) else {
            return Err(err(format!(
                "the sensor frame at {t} ns lacks its camera image or BEV grid"
            )));
        };
        let (target_point, command) = *targets
            .get(&t)
            .ok_or_else(|| err(format!("no /route/target at {t} ns")))?;
        frames.push(Frame {
            time_s: t as f64 * 1e-9,
            log_time_ns: t,
            rgb_jpeg: rgb,
            bev,
            depth: p.depth,
            semantic: p.semantic,
            image_size: p.image_size,
            target_point,
            command,
            speed_mps: *speeds
                .get(&t)
                .ok_or_else(|| err(format!("no /ego/state at {t} ns")))?,
            control: *controls
                .get(&t)
                .ok_or_else(|| err(format!("no /ego/control at {t} ns")))?,
        });
    }
    if frames.is_empty() {
        return Err(err("the episode has no sensor frames".into()));
    }
    Ok(EpisodeData {
        path: path.to_owned(),
        physics,
        summary,
        poses,
        frames,
    })
}
