//! The policy protocol (docs/evaluation.md): MessagePack maps, each framed by its length as a
//! 4-byte little-endian unsigned integer, over the policy process's stdin (from mvdata) and
//! stdout (from the policy). Every map has a `type`. Arrays are `{dtype, shape, data}` maps, as
//! in shard samples.

use std::io::{Read, Write};

use serde::{Deserialize, Serialize};

use mvdata_schemas::Array;
use mvdata_sim::geometry::Vec2;

use mvdata_sim::dynamics::Control;
use mvdata_sim::waypoint_controller::{MIN_WAYPOINTS, WAYPOINT_INTERVAL_S};

/// The protocol's name and version, in both hellos.
pub const PROTOCOL: &str = "mvdata-policy";
pub const PROTOCOL_VERSION: u32 = 1;
/// A frame larger than this is refused (a policy writing text to stdout, say), bytes.
pub const MAX_FRAME_BYTES: usize = 64 << 20;
/// Most waypoints an action may carry.
pub const MAX_WAYPOINTS: usize = 64;
/// Fields of an observation, in the order of docs/evaluation.md.
pub const OBSERVATION_FIELDS: [&str; 18] = [
    "rgb_jpeg",
    "lidar_bev",
    "target_point",
    "command",
    "speed",
    "physics",
    "physics_mask",
    "physics_raw",
    "vehicle",
    "episode",
    "time_s",
    "step",
    "route",
    "light_state",
    "light_distance_m",
    "actors",
    "actors_mask",
    "speed_limit_mps",
];

/// The sensors a policy reads, from the fields its hello names (`reads`): the camera for
/// `rgb_jpeg`, the LiDAR for `lidar_bev`. A policy that names nothing reads everything.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Reads {
    pub camera: bool,
    pub lidar: bool,
}

impl Reads {
    pub const EVERYTHING: Reads = Reads {
        camera: true,
        lidar: true,
    };

    /// What the named fields need; a name that is not an observation field is refused.
    pub fn of(fields: Option<&[String]>) -> Result<Reads, BadReply> {
        let Some(fields) = fields else {
            return Ok(Reads::EVERYTHING);
        };
        if let Some(unknown) = fields
            .iter()
            .find(|f| !OBSERVATION_FIELDS.contains(&f.as_str()))
        {
            return Err(BadReply(format!(
                "named `{unknown}` in its hello's `reads`, which is not an observation field (they are: {})",
                OBSERVATION_FIELDS.join(", ")
            )));
        }
        let named = |name: &str| fields.iter().any(|f| f == name);
        Ok(Reads {
            camera: named("rgb_jpeg"),
            lidar: named("lidar_bev"),
        })
    }
}

/// Why a frame could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    #[error("the pipe closed")]
    Closed,
    #[error(
        "a frame of {0} bytes (at most {MAX_FRAME_BYTES}): is something printing to stdout? The protocol owns it; print to stderr"
    )]
    TooLarge(usize),
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Writes one frame and flushes it.
pub fn write_frame(out: &mut impl Write, message: &impl Serialize) -> Result<(), FrameError> {
    let body = rmp_serde::to_vec_named(message).expect("protocol messages always serialise");
    out.write_all(&(body.len() as u32).to_le_bytes())?;
    out.write_all(&body)?;
    out.flush()?;
    Ok(())
}

/// Reads one frame's bytes; [`FrameError::Closed`] at a clean end of the stream.
pub fn read_frame(input: &mut impl Read) -> Result<Vec<u8>, FrameError> {
    let mut len = [0u8; 4];
    match input.read_exact(&mut len) {
        Ok(()) => {}
        Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Err(FrameError::Closed),
        Err(e) => return Err(e.into()),
    }
    let len = u32::from_le_bytes(len) as usize;
    if len > MAX_FRAME_BYTES {
        return Err(FrameError::TooLarge(len));
    }
    let mut body = vec![0u8; len];
    input.read_exact(&mut body).map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            FrameError::Closed
        } else {
            e.into()
        }
    })?;
    Ok(body)
}

/// The action layout, as the hello describes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionLayout {
    /// `"float32 [N, 2]"`, ego frame (x forward, y left, m).
    pub waypoints: String,
    pub min_waypoints: usize,
    pub max_waypoints: usize,
    pub waypoint_interval_s: f64,
    /// Optional fields an action may have.
    pub optional: Vec<String>,
}

/// mvdata's hello, the first message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Hello {
    #[serde(rename = "type")]
    pub kind: String,
    pub protocol: String,
    pub protocol_version: u32,
    pub observation_fields: Vec<String>,
    /// Camera image width and height, px, and horizontal field of view, degrees.
    pub camera: (u32, u32, f64),
    pub lidar_bev_shape: Vec<u32>,
    pub route_points: usize,
    pub physics_dimension_names: Vec<String>,
    pub action: ActionLayout,
    pub policy_hz: u32,
    pub step_length_s: f64,
    /// The limit on one answer, s.
    pub timeout_s: f64,
}

/// The start of an episode (no answer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStart {
    #[serde(rename = "type")]
    pub kind: String,
    pub episode: String,
    pub vehicle: String,
    pub seed: u64,
    pub route_index: usize,
}

/// The end of an episode, with its scores (no answer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeEnd {
    #[serde(rename = "type")]
    pub kind: String,
    pub episode: String,
    /// `clean`, `infraction`, or `failed` when the episode failed.
    pub status: String,
    pub route_completion: f64,
    pub infraction_penalty: f64,
    pub driving_score: f64,
}

/// The last message: the policy should exit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bye {
    #[serde(rename = "type")]
    pub kind: String,
}

/// One observation: a shard sample's fields without its labels, plus the step. The sensor
/// fields are left out when the policy's hello named fields without them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationMessage {
    #[serde(rename = "type")]
    pub kind: String,
    /// The front camera's JPEG, as recorded.
    #[serde(with = "serde_bytes", default, skip_serializing_if = "Option::is_none")]
    pub rgb_jpeg: Option<Vec<u8>>,
    /// uint8 [2, 256, 256]: channel 0 at ground level, 1 above; row 0 front, column 0 left.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lidar_bev: Option<Array>,
    /// float32 `[2]`: the route target point in the ego frame.
    pub target_point: Array,
    pub command: u32,
    /// m/s.
    pub speed: f32,
    pub physics: Array,
    pub physics_mask: Array,
    pub physics_raw: Array,
    pub vehicle: String,
    pub episode: String,
    pub time_s: f64,
    /// The 20 Hz step (a shard sample's `frame` is `step / 5`).
    pub step: u64,
    /// float32 [K, 2], K <= 64: the next dense route points, 1 m apart, ego frame.
    pub route: Array,
    /// The signal the ego obeys next: 0 none within 100 m, 1 green, 2 yellow, 3 red ...
    pub light_state: u32,
    /// ... and the distance from the front bumper to its stop line (100 when none), m.
    pub light_distance_m: f32,
    /// float32 `[32, 8]`: the nearest road users (docs/evaluation.md), and their uint8 `[32]` mask.
    pub actors: Array,
    pub actors_mask: Array,
    /// The lane's speed limit, m/s.
    pub speed_limit_mps: f32,
}

/// Waypoints as a policy may send them: `[[x, y], ...]` or a float32/float64 array.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum WaypointsIn {
    Lists(Vec<Vec<f64>>),
    Array(Array),
}

/// Direct controls, CARLA's ranges (steer positive left in our frame).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct ControlIn {
    pub throttle: f64,
    pub steer: f64,
    pub brake: f64,
}

/// Anything the policy sends: its hello or an action (fields by `type`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Reply {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(default)]
    pub protocol_version: Option<u32>,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub waypoints: Option<WaypointsIn>,
    #[serde(default)]
    pub target_speed_mps: Option<f64>,
    #[serde(default)]
    pub control: Option<ControlIn>,
    /// In the policy's hello: the observation fields it reads (absent: every field).
    #[serde(default)]
    pub reads: Option<Vec<String>>,
}

/// A checked action.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Waypoints (ego frame at the observation), optionally with a target speed.
    Waypoints {
        waypoints: Vec<Vec2>,
        target_speed_mps: Option<f64>,
    },
    /// Throttle, steer and brake, clamped to their ranges.
    Control(Control),
}

/// A reply that breaks the protocol (the text says what the policy did, after "the policy").
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct BadReply(pub String);

/// Parses and checks a reply of `kind`.
pub fn parse_reply(bytes: &[u8], kind: &str) -> Result<Reply, BadReply> {
    let reply: Reply = rmp_serde::from_slice(bytes)
        .map_err(|e| BadReply(format!("sent a message that is not a protocol map ({e})")))?;
    if reply.kind != kind {
        return Err(BadReply(format!(
            "sent a message of type `{}` where `{kind}` was due",
            reply.kind
        )));
    }
    Ok(reply)
}

/// The action of an `action` reply, checked: finite numbers, waypoints of shape [N, 2] with
/// `MIN_WAYPOINTS <= N <= MAX_WAYPOINTS`, a target speed >= 0.
pub fn action_of(reply: &Reply) -> Result<Action, BadReply> {
    if let Some(c) = reply.control {
        for (name, v) in [
            ("throttle", c.throttle),
            ("steer", c.steer),
            ("brake", c.brake),
        ] {
            if !v.is_finite() {
                return Err(BadReply(format!("returned control.{name} = {v}")));
            }
        }
        return Ok(Action::Control(Control {
            throttle: c.throttle.clamp(0.0, 1.0),
            steer: c.steer.clamp(-1.0, 1.0),
            brake: c.brake.clamp(0.0, 1.0),
        }));
    }
    let Some(waypoints) = &reply.waypoints else {
        return Err(BadReply(
            "returned an action with neither `waypoints` nor `control`".into(),
        ));
    };
    let points = waypoints_of(waypoints)?;
    if !(MIN_WAYPOINTS..=MAX_WAYPOINTS).contains(&points.len()) {
        return Err(BadReply(format!(
            "returned {} waypoints (the controller reads {MIN_WAYPOINTS} to {MAX_WAYPOINTS}, {WAYPOINT_INTERVAL_S} s apart)",
            points.len()
        )));
    }
    if let Some((i, p)) = points
        .iter()
        .enumerate()
        .find(|(_, p)| !(p.x.is_finite() && p.y.is_finite()))
    {
        return Err(BadReply(format!(
            "returned waypoint {i} = ({}, {})",
            p.x, p.y
        )));
    }
    if let Some(v) = reply.target_speed_mps
        && !(v.is_finite() && v >= 0.0)
    {
        return Err(BadReply(format!("returned target_speed_mps = {v}")));
    }
    Ok(Action::Waypoints {
        waypoints: points,
        target_speed_mps: reply.target_speed_mps,
    })
}

fn waypoints_of(w: &WaypointsIn) -> Result<Vec<Vec2>, BadReply> {
    match w {
        WaypointsIn::Lists(rows) => rows
            .iter()
            .enumerate()
            .map(|(i, row)| match row.as_slice() {
                [x, y] => Ok(Vec2::new(*x, *y)),
                _ => Err(BadReply(format!(
                    "returned waypoint {i} with {} numbers (shape [N, 2] wanted)",
                    row.len()
                ))),
            })
            .collect(),
        WaypointsIn::Array(a) => {
            if a.shape.len() != 2 || a.shape[1] != 2 {
                return Err(BadReply(format!(
                    "returned waypoints of shape {:?} (shape [N, 2] wanted)",
                    a.shape
                )));
            }
            let n = a.shape[0] as usize;
            let values: Vec<f64> = match a.dtype.as_str() {
                "float32" if a.data.len() == 8 * n => {
                    a.as_f32().into_iter().map(f64::from).collect()
                }
                "float64" if a.data.len() == 16 * n => a
                    .data
                    .chunks_exact(8)
                    .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
                    .collect(),
                "float32" | "float64" => {
                    return Err(BadReply(format!(
                        "returned waypoints of shape {:?} with {} bytes of {}",
                        a.shape,
                        a.data.len(),
                        a.dtype
                    )));
                }
                other => {
                    return Err(BadReply(format!(
                        "returned waypoints of dtype `{other}` (float32 or float64 wanted)"
                    )));
                }
            };
            Ok(values
                .chunks_exact(2)
                .map(|p| Vec2::new(p[0], p[1]))
                .collect())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn msgpack(v: serde_json::Value) -> Vec<u8> {
        rmp_serde::to_vec_named(&v).unwrap()
    }

    #[test]
    fn frames_round_trip_and_a_cut_stream_reads_as_closed() {
        let mut buf = Vec::new();
        let bye = Bye { kind: "bye".into() };
        write_frame(&mut buf, &bye).unwrap();
        write_frame(&mut buf, &bye).unwrap();
        let mut r = &buf[..];
        let one = read_frame(&mut r).unwrap();
        assert_eq!(
            u32::from_le_bytes(buf[..4].try_into().unwrap()) as usize,
            one.len()
        );
        let back: Bye = rmp_serde::from_slice(&one).unwrap();
        assert_eq!(back, bye);
        read_frame(&mut r).unwrap();
        assert!(matches!(read_frame(&mut r), Err(FrameError::Closed)));
        let mut cut = &buf[..buf.len() - 1];
        read_frame(&mut cut).unwrap();
        assert!(matches!(read_frame(&mut cut), Err(FrameError::Closed)));
        let huge = ((MAX_FRAME_BYTES + 1) as u32).to_le_bytes();
        assert!(matches!(
            read_frame(&mut &huge[..]),
            Err(FrameError::TooLarge(_))
        ));
    }

    #[test]
    fn waypoints_are_read_as_lists_or_arrays_and_checked() {
        let lists =
            msgpack(json!({"type": "action", "waypoints": [[1, 0], [2, 0.5], [3, 1], [4, 1.5]]}));
        let reply = parse_reply(&lists, "action").unwrap();
        let Action::Waypoints {
            waypoints,
            target_speed_mps,
        } = action_of(&reply).unwrap()
        else {
            panic!("waypoints expected");
        };
        assert_eq!(waypoints[1], Vec2::new(2.0, 0.5));
        assert_eq!(target_speed_mps, None);

        let array = Array::f32(&[4, 2], [1.0, 0.0, 2.0, 0.0, 3.0, 0.0, 4.0, 0.0]);
        let bytes = rmp_serde::to_vec_named(&serde_json::json!({"type": "action"})).unwrap();
        assert!(action_of(&parse_reply(&bytes, "action").unwrap()).is_err());
        #[derive(Serialize)]
        struct WithArray {
            #[serde(rename = "type")]
            kind: &'static str,
            waypoints: Array,
            target_speed_mps: f64,
        }
        let bytes = rmp_serde::to_vec_named(&WithArray {
            kind: "action",
            waypoints: array,
            target_speed_mps: 4.0,
        })
        .unwrap();
        let action = action_of(&parse_reply(&bytes, "action").unwrap()).unwrap();
        assert_eq!(
            action,
            Action::Waypoints {
                waypoints: (1..=4).map(|i| Vec2::new(i as f64, 0.0)).collect(),
                target_speed_mps: Some(4.0),
            }
        );
    }

    #[test]
    fn bad_actions_say_what_was_wrong() {
        let err = |v: serde_json::Value| {
            let reply = parse_reply(&msgpack(v), "action");
            match reply {
                Err(e) => e.0,
                Ok(r) => action_of(&r).unwrap_err().0,
            }
        };
        assert!(
            err(json!({"type": "action", "waypoints": [[1, 0], [2, 0]]}))
                .contains("returned 2 waypoints")
        );
        assert!(
            err(json!({"type": "action", "waypoints": [[1, 0, 0], [2, 0], [3, 0], [4, 0]]}))
                .contains("waypoint 0 with 3 numbers")
        );
        assert!(err(json!({"type": "hello"})).contains("`hello` where `action`"));
        assert!(
            err(json!({"type": "action", "control": {"throttle": 0.5}}))
                .contains("not a protocol map")
        );
        assert!(err(json!({"type": "action", "waypoints": [[1, 0], [2, 0], [3, 0], [4, 0]], "target_speed_mps": -1.0})).contains("target_speed_mps = -1"));
        // NaN cannot be written in JSON; MessagePack carries it.
        #[derive(Serialize)]
        struct Nan {
            #[serde(rename = "type")]
            kind: &'static str,
            waypoints: Vec<[f64; 2]>,
        }
        let bytes = rmp_serde::to_vec_named(&Nan {
            kind: "action",
            waypoints: vec![[1.0, 0.0], [f64::NAN, 0.0], [3.0, 0.0], [4.0, 0.0]],
        })
        .unwrap();
        let e = action_of(&parse_reply(&bytes, "action").unwrap()).unwrap_err();
        assert!(e.0.contains("waypoint 1 = (NaN, 0)"), "{e}");
        assert!(
            parse_reply(b"\xc1", "action")
                .unwrap_err()
                .0
                .contains("not a protocol map")
        );
    }

    #[test]
    fn direct_controls_are_clamped_to_carlas_ranges() {
        let reply = parse_reply(
            &msgpack(json!({"type": "action", "control": {"throttle": 1.5, "steer": -2.0, "brake": 0.0}})),
            "action",
        )
        .unwrap();
        assert_eq!(
            action_of(&reply).unwrap(),
            Action::Control(Control {
                throttle: 1.0,
                steer: -1.0,
                brake: 0.0
            })
        );
    }
}
