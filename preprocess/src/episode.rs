//! Reads one episode file into what the samples need: 20 Hz ego poses, speeds and controls,
//! the 4 Hz sensor frames (JPEG, BEV, optionally depth and semantics), route targets, the
//! physics message and the summary. Any corrupt, truncated or foreign file is an error that
//! names the file and what is wrong; nothing panics.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use prost::Message;

use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::mv;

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

/// Reads an episode file.
pub fn read_episode(path: &Path, wanted: Wanted) -> Result<EpisodeData, EpisodeError> {
    let bytes = std::fs::read(path).map_err(|e| EpisodeError {
        path: path.to_owned(),
        what: format!("cannot read: {e}"),
    })?;
    read_episode_bytes(&bytes, path, wanted)
}

/// Receives (topic, log time in ns, payload) of each message.
pub type MessageHandler<'a, E> = dyn FnMut(&str, u64, &[u8]) -> Result<(), E> + 'a;

/// Why [`for_each_message`] stopped early.
#[derive(Debug)]
pub enum MessageError<E> {
    Mcap(String),
    Handler(E),
}

/// Calls `f(topic, log_time_ns, data)` for every message, in file order. Each chunk's CRC is
/// checked before any of its records is parsed, and records are limited in length, so corrupt
/// input is an error, never a huge allocation.
pub fn for_each_message<E>(
    bytes: &[u8],
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    walk(bytes, false, &mut BTreeMap::new(), None, f)
}

/// Like [`for_each_message`] for the messages of some topics only: through the summary's chunk
/// indexes, chunks without any of them are skipped without being decompressed (episodes keep the
/// large sensor payloads in chunks of their own). Without a summary it reads everything.
pub fn for_each_message_of<E>(
    bytes: &[u8],
    topics: &[&str],
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    let Ok(Some(summary)) = mcap::Summary::read(bytes) else {
        return for_each_message(bytes, f);
    };
    let mut channels: BTreeMap<u16, String> = summary
        .channels
        .iter()
        .map(|(id, c)| (*id, c.topic.clone()))
        .collect();
    let wanted: BTreeSet<u16> = channels
        .iter()
        .filter(|(_, t)| topics.contains(&t.as_str()))
        .map(|(id, _)| *id)
        .collect();
    let mut chunks: Vec<&mcap::records::ChunkIndex> = summary.chunk_indexes.iter().collect();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    for chunk in chunks {
        if !chunk
            .message_index_offsets
            .keys()
            .any(|id| wanted.contains(id))
        {
            continue;
        }
        let record = usize::try_from(chunk.chunk_start_offset)
            .ok()
            .zip(usize::try_from(chunk.chunk_length).ok())
            .and_then(|(start, len)| bytes.get(start..start.checked_add(len)?))
            .ok_or_else(|| {
                MessageError::Mcap(format!(
                    "corrupt MCAP: a chunk index points outside the file (offset {})",
                    chunk.chunk_start_offset
                ))
            })?;
        walk(record, true, &mut channels, Some(&wanted), f)?;
    }
    Ok(())
}

/// Walks the records of `buf` (a whole file, or one bare chunk record) and hands on messages.
fn walk<E>(
    buf: &[u8],
    bare_record: bool,
    channels: &mut BTreeMap<u16, String>,
    only: Option<&BTreeSet<u16>>,
    f: &mut MessageHandler<'_, E>,
) -> Result<(), MessageError<E>> {
    use mcap::records::Record;
    use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
    let options = LinearReaderOptions::default()
        .with_skip_start_magic(bare_record)
        .with_skip_end_magic(bare_record)
        .with_prevalidate_chunk_crcs(true)
        .with_record_length_limit(MAX_CHUNK_BYTES as usize);
    let mut reader = LinearReader::new_with_options(options);
    let mut remaining = buf;
    let mcap_err =
        |e: mcap::McapError| MessageError::Mcap(format!("corrupt or truncated MCAP: {e}"));
    while let Some(event) = reader.next_event() {
        match event.map_err(mcap_err)? {
            LinearReadEvent::ReadRequest(n) => {
                let k = n.min(remaining.len());
                reader.insert(k).copy_from_slice(&remaining[..k]);
                reader.notify_read(k);
                remaining = &remaining[k..];
            }
            LinearReadEvent::Record { opcode, data } => {
                match mcap::parse_record(opcode, data).map_err(mcap_err)? {
                    Record::Channel(c) => {
                        channels.insert(c.id, c.topic);
                    }
                    Record::Message { header, data } => {
                        if only.is_some_and(|ids| !ids.contains(&header.channel_id)) {
                            continue;
                        }
                        let topic = channels.get(&header.channel_id).ok_or_else(|| {
                            MessageError::Mcap(format!(
                                "corrupt MCAP: a message on unknown channel {}",
                                header.channel_id
                            ))
                        })?;
                        f(topic, header.log_time, &data).map_err(MessageError::Handler)?;
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(())
}

/// Largest decompressed chunk accepted, bytes (mvcollect writes 4 MiB chunks).
const MAX_CHUNK_BYTES: u64 = 256 << 20;

/// Refuses chunks whose header claims more decompressed bytes than any episode chunk has: the
/// MCAP reader would try to allocate that much at once (found by fuzzing: an edited size field
/// asked for 8 EB and aborted the process).
pub fn precheck_chunks(bytes: &[u8]) -> Result<(), String> {
    const CHUNK: u8 = 0x06;
    let le = |b: &[u8], at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
    };
    let mut at = 8; // after the magic
    while at + 9 <= bytes.len() {
        let op = bytes[at];
        let Some(len) = le(bytes, at + 1) else { break };
        let body = at + 9;
        if op == CHUNK
            && let Some(uncompressed) = le(bytes, body + 16)
            && uncompressed > MAX_CHUNK_BYTES
        {
            return Err(format!(
                "corrupt MCAP: a chunk at byte {at} claims {uncompressed} decompressed bytes"
            ));
        }
        match usize::try_from(len).ok().and_then(|l| body.checked_add(l)) {
            Some(next) if next <= bytes.len() => at = next,
            // A length past the end: the MCAP reader reports the truncation itself.
            _ => break,
        }
    }
    Ok(())
}

/// Reads an episode from its bytes (`path` names it in errors).
pub fn read_episode_bytes(
    bytes: &[u8],
    path: &Path,
    wanted: Wanted,
) -> Result<EpisodeData, EpisodeError> {
    let err = |what: String| EpisodeError {
        path: path.to_owned(),
        what,
    };
    if bytes.len() < 8 || &bytes[..8] != b"\x89MCAP0\r\n" {
        return Err(err("not an MCAP file (bad magic)".into()));
    }
    precheck_chunks(bytes).map_err(err)?;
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
                let s = mv::EgoState::decode(data).map_err(decode_err)?;
                let p = s.position_world_m.unwrap_or_default();
                speeds.insert(t, s.speed_mps as f32);
                poses.push(PoseSample {
                    time_s: s.time_s,
                    x_m: p.x,
                    y_m: p.y,
                    yaw_rad: s.yaw_rad,
                    speed_mps: s.speed_mps,
                });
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
    for_each_message_of(bytes, &topics, &mut handle).map_err(|e| match e {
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
