//! The one typed decoder of episode files: every message of a topic the format defines
//! (`mvdata_schemas::topics::Topic`) decoded to its type, the errors of a message that does not
//! decode or is missing, and the vehicle physics an episode was recorded with. The shards, the
//! TransFuser++ export and the Rerun view all read episodes through it.

use std::path::Path;

use prost::Message as _;

use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::mv;
use mvdata_schemas::topics::Topic;
use mvdata_schemas::{PhysicsLayout, PhysicsVector, VehicleProfile};

use crate::mcap_io::{self, McapError, MessageError, Source};

/// One decoded message, by topic.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    CameraRgb(fg::CompressedImage),
    CameraDepth(fg::RawImage),
    CameraSemantic(fg::RawImage),
    CameraCalibration(fg::CameraCalibration),
    CameraAugRgb(fg::CompressedImage),
    CameraAugDepth(fg::RawImage),
    CameraAugSemantic(fg::RawImage),
    CameraAugShift(mv::CameraShift),
    BevSemantic(fg::Grid),
    BevSemanticAug(fg::Grid),
    LidarPoints(fg::PointCloud),
    LidarBev(fg::Grid),
    Tf(fg::FrameTransforms),
    SceneActors(fg::SceneUpdate),
    EgoState(mv::EgoState),
    EgoControl(mv::EgoControl),
    ExpertPlan(mv::ExpertPlan),
    PolicyAction(mv::PolicyAction),
    RouteTarget(mv::RouteTarget),
    VehiclePhysics(mv::VehiclePhysics),
    TrafficLights(mv::TrafficLights),
    Privileged(mv::PrivilegedObservation),
    Infraction(mv::Infraction),
    ScenarioEvent(mv::ScenarioEvent),
    EpisodeSummary(mv::EpisodeSummary),
}

impl Message {
    /// The topic the message was read from.
    pub fn topic(&self) -> Topic {
        match self {
            Message::CameraRgb(_) => Topic::CameraRgb,
            Message::CameraDepth(_) => Topic::CameraDepth,
            Message::CameraSemantic(_) => Topic::CameraSemantic,
            Message::CameraCalibration(_) => Topic::CameraCalibration,
            Message::CameraAugRgb(_) => Topic::CameraAugRgb,
            Message::CameraAugDepth(_) => Topic::CameraAugDepth,
            Message::CameraAugSemantic(_) => Topic::CameraAugSemantic,
            Message::CameraAugShift(_) => Topic::CameraAugShift,
            Message::BevSemantic(_) => Topic::BevSemantic,
            Message::BevSemanticAug(_) => Topic::BevSemanticAug,
            Message::LidarPoints(_) => Topic::LidarPoints,
            Message::LidarBev(_) => Topic::LidarBev,
            Message::Tf(_) => Topic::Tf,
            Message::SceneActors(_) => Topic::SceneActors,
            Message::EgoState(_) => Topic::EgoState,
            Message::EgoControl(_) => Topic::EgoControl,
            Message::ExpertPlan(_) => Topic::ExpertPlan,
            Message::PolicyAction(_) => Topic::PolicyAction,
            Message::RouteTarget(_) => Topic::RouteTarget,
            Message::VehiclePhysics(_) => Topic::VehiclePhysics,
            Message::TrafficLights(_) => Topic::TrafficLights,
            Message::Privileged(_) => Topic::Privileged,
            Message::Infraction(_) => Topic::Infractions,
            Message::ScenarioEvent(_) => Topic::ScenarioEvents,
            Message::EpisodeSummary(_) => Topic::EpisodeSummary,
        }
    }
}

/// A point cloud whose layout is not x, y, z as f32.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CloudError {
    #[error("no field {0:?}")]
    NoField(&'static str),
    #[error("bad point stride {0}")]
    Stride(usize),
}

/// The x, y, z of each point of a cloud (f32 fields, found by name).
pub fn cloud_xyz(cloud: &fg::PointCloud) -> Result<Vec<[f32; 3]>, CloudError> {
    let offset = |name: &'static str| {
        cloud
            .fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| f.offset as usize)
            .ok_or(CloudError::NoField(name))
    };
    let (ox, oy, oz) = (offset("x")?, offset("y")?, offset("z")?);
    let stride = cloud.point_stride as usize;
    if stride < 12 || [ox, oy, oz].iter().any(|o| o + 4 > stride) {
        return Err(CloudError::Stride(stride));
    }
    let f = |p: &[u8], at: usize| f32::from_le_bytes([p[at], p[at + 1], p[at + 2], p[at + 3]]);
    Ok(cloud
        .data
        .chunks_exact(stride)
        .map(|p| [f(p, ox), f(p, oy), f(p, oz)])
        .collect())
}

/// A message whose bytes are not its topic's type.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("message on {topic} at {log_time_ns} ns does not decode")]
pub struct DecodeError {
    pub topic: Topic,
    pub log_time_ns: u64,
    #[source]
    pub source: prost::DecodeError,
}

/// Decodes one message of `topic`.
pub fn decode(topic: Topic, log_time_ns: u64, data: &[u8]) -> Result<Message, DecodeError> {
    let decoded = match topic {
        Topic::CameraRgb => fg::CompressedImage::decode(data).map(Message::CameraRgb),
        Topic::CameraDepth => fg::RawImage::decode(data).map(Message::CameraDepth),
        Topic::CameraSemantic => fg::RawImage::decode(data).map(Message::CameraSemantic),
        Topic::CameraCalibration => {
            fg::CameraCalibration::decode(data).map(Message::CameraCalibration)
        }
        Topic::CameraAugRgb => fg::CompressedImage::decode(data).map(Message::CameraAugRgb),
        Topic::CameraAugDepth => fg::RawImage::decode(data).map(Message::CameraAugDepth),
        Topic::CameraAugSemantic => fg::RawImage::decode(data).map(Message::CameraAugSemantic),
        Topic::CameraAugShift => mv::CameraShift::decode(data).map(Message::CameraAugShift),
        Topic::BevSemantic => fg::Grid::decode(data).map(Message::BevSemantic),
        Topic::BevSemanticAug => fg::Grid::decode(data).map(Message::BevSemanticAug),
        Topic::LidarPoints => fg::PointCloud::decode(data).map(Message::LidarPoints),
        Topic::LidarBev => fg::Grid::decode(data).map(Message::LidarBev),
        Topic::Tf => fg::FrameTransforms::decode(data).map(Message::Tf),
        Topic::SceneActors => fg::SceneUpdate::decode(data).map(Message::SceneActors),
        Topic::EgoState => mv::EgoState::decode(data).map(Message::EgoState),
        Topic::EgoControl => mv::EgoControl::decode(data).map(Message::EgoControl),
        Topic::ExpertPlan => mv::ExpertPlan::decode(data).map(Message::ExpertPlan),
        Topic::PolicyAction => mv::PolicyAction::decode(data).map(Message::PolicyAction),
        Topic::RouteTarget => mv::RouteTarget::decode(data).map(Message::RouteTarget),
        Topic::VehiclePhysics => mv::VehiclePhysics::decode(data).map(Message::VehiclePhysics),
        Topic::TrafficLights => mv::TrafficLights::decode(data).map(Message::TrafficLights),
        Topic::Privileged => mv::PrivilegedObservation::decode(data).map(Message::Privileged),
        Topic::Infractions => mv::Infraction::decode(data).map(Message::Infraction),
        Topic::ScenarioEvents => mv::ScenarioEvent::decode(data).map(Message::ScenarioEvent),
        Topic::EpisodeSummary => mv::EpisodeSummary::decode(data).map(Message::EpisodeSummary),
    };
    decoded.map_err(|source| DecodeError {
        topic,
        log_time_ns,
        source,
    })
}

/// Why reading decoded messages stopped early.
#[derive(Debug)]
pub enum ReadError<E> {
    /// The MCAP container is corrupt, truncated or not MCAP.
    Mcap(McapError),
    /// A message does not decode.
    Decode(DecodeError),
    /// The handler stopped the walk.
    Handler(E),
}

impl<E: std::fmt::Display> std::fmt::Display for ReadError<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ReadError::Mcap(e) => e.fmt(f),
            ReadError::Decode(e) => e.fmt(f),
            ReadError::Handler(e) => e.fmt(f),
        }
    }
}

/// Transparent: the message and the causes are the inner error's.
impl<E: std::error::Error + 'static> std::error::Error for ReadError<E> {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            ReadError::Mcap(e) => e.source(),
            ReadError::Decode(e) => e.source(),
            ReadError::Handler(e) => e.source(),
        }
    }
}

/// Receives (log time in ns, message) of each decoded message.
pub type DecodedHandler<'a, E> = dyn FnMut(u64, Message) -> Result<(), E> + 'a;

fn forward<'a, E: 'a>(
    f: &'a mut DecodedHandler<'_, E>,
) -> impl FnMut(&str, u64, &[u8]) -> Result<(), ReadError<E>> + 'a {
    move |name, t, data| match Topic::from_name(name) {
        Some(topic) => {
            f(t, decode(topic, t, data).map_err(ReadError::Decode)?).map_err(ReadError::Handler)
        }
        // Topics this format does not define (another tool's) are not ours to read.
        None => Ok(()),
    }
}

fn flatten<E>(e: MessageError<ReadError<E>>) -> ReadError<E> {
    match e {
        MessageError::Mcap(what) => ReadError::Mcap(what),
        MessageError::Handler(e) => e,
    }
}

/// Calls `f` with each message of `topics`, chunk by chunk in file order, reading only the
/// chunks that hold any of them. The file must start with the MCAP magic.
pub fn for_each_of<E, S: Source + ?Sized>(
    source: &S,
    topics: &[Topic],
    f: &mut DecodedHandler<'_, E>,
) -> Result<(), ReadError<E>> {
    mcap_io::check_magic(source).map_err(ReadError::Mcap)?;
    let names: Vec<&str> = topics.iter().map(|t| t.as_str()).collect();
    mcap_io::for_each_message_of(source, &names, &mut forward(f)).map_err(flatten)
}

/// Calls `f` with every message of a whole file in memory, in file order.
pub fn for_each<E>(bytes: &[u8], f: &mut DecodedHandler<'_, E>) -> Result<(), ReadError<E>> {
    mcap_io::check_magic(bytes).map_err(ReadError::Mcap)?;
    mcap_io::for_each_message(bytes, &mut forward(f)).map_err(flatten)
}

/// A message an episode lacks: once per episode (`at_ns` None) or at a step's time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub struct Missing {
    pub topic: Topic,
    pub at_ns: Option<u64>,
}

impl std::fmt::Display for Missing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.at_ns {
            Some(t) => write!(f, "no {} at {t} ns", self.topic),
            None => {
                let hint = match self.topic {
                    Topic::VehiclePhysics => " (not an mvcollect episode?)",
                    Topic::EpisodeSummary => " (unfinished episode?)",
                    _ => "",
                };
                write!(f, "no {} message{hint}", self.topic)
            }
        }
    }
}

/// `value`, or the error that the episode has no message of `topic`.
pub fn require<T>(value: Option<T>, topic: Topic) -> Result<T, Missing> {
    value.ok_or(Missing { topic, at_ns: None })
}

/// `value`, or the error that the episode has no message of `topic` at `t` ns.
pub fn require_at<T>(value: Option<T>, topic: Topic, t: u64) -> Result<T, Missing> {
    value.ok_or(Missing {
        topic,
        at_ns: Some(t),
    })
}

/// Why an episode's physics cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum PhysicsError {
    #[error("{}: cannot read", path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {what}", path.display())]
    Episode {
        path: std::path::PathBuf,
        what: String,
    },
    /// The profile in the message is not a valid vehicle file (the error names the episode).
    #[error(transparent)]
    Profile(Box<mvdata_schemas::ProfileError>),
    #[error("{}", path.display())]
    Layout {
        path: std::path::PathBuf,
        #[source]
        source: Box<mvdata_schemas::ProfileError>,
    },
}

/// The vehicle an episode was recorded with: its physics message and the profile in it.
#[derive(Debug, Clone)]
pub struct EpisodeVehicle {
    pub message: mv::VehiclePhysics,
    pub profile: VehicleProfile,
}

impl EpisodeVehicle {
    /// The profile from a physics message (`path` names the episode in errors).
    pub fn from_message(
        message: mv::VehiclePhysics,
        path: &Path,
    ) -> Result<EpisodeVehicle, PhysicsError> {
        let mut profiles = mvdata_schemas::parse_profiles(
            &message.profile_toml,
            &format!("{} ({})", path.display(), Topic::VehiclePhysics),
        )
        .map_err(|e| PhysicsError::Profile(Box::new(e)))?;
        // parse_profiles refuses a file without a vehicle.
        let profile = profiles.swap_remove(0);
        Ok(EpisodeVehicle { message, profile })
    }

    /// The profile's physics vector in `layout`.
    pub fn vector(
        &self,
        layout: PhysicsLayout,
        path: &Path,
    ) -> Result<PhysicsVector, PhysicsError> {
        layout
            .vector(&self.profile)
            .map_err(|source| PhysicsError::Layout {
                path: path.to_owned(),
                source: Box::new(source),
            })
    }
}

/// Reads only the physics of the episode at `path` (the one chunk that holds it).
pub fn read_vehicle(path: &Path) -> Result<EpisodeVehicle, PhysicsError> {
    let source = mcap_io::FileSource::open(path).map_err(|source| PhysicsError::Io {
        path: path.to_owned(),
        source,
    })?;
    let episode = |what: String| PhysicsError::Episode {
        path: path.to_owned(),
        what,
    };
    let mut found = None;
    // The handler's error ends the walk at the first physics message.
    let walk = for_each_of(&source, &[Topic::VehiclePhysics], &mut |_, m| {
        found = Some(m);
        Err(())
    });
    match walk {
        Ok(()) | Err(ReadError::Handler(())) => {}
        Err(ReadError::Mcap(e)) => return Err(episode(e.0)),
        Err(ReadError::Decode(e)) => return Err(episode(mvdata_schemas::error_chain(&e))),
    }
    let Some(Message::VehiclePhysics(message)) = found else {
        let missing = Missing {
            topic: Topic::VehiclePhysics,
            at_ns: None,
        };
        return Err(episode(missing.to_string()));
    };
    EpisodeVehicle::from_message(message, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cloud of `points` laid out as `fields` (name, offset, f32 or u8) in `stride` bytes.
    fn cloud(points: &[[f32; 4]], fields: &[(&str, u32, bool)], stride: usize) -> fg::PointCloud {
        use fg::packed_element_field::NumericType;
        let mut data = vec![0u8; points.len() * stride];
        for (bytes, p) in data.chunks_exact_mut(stride).zip(points) {
            for (i, &(_, offset, is_f32)) in fields.iter().enumerate() {
                let at = offset as usize;
                if is_f32 {
                    bytes[at..at + 4].copy_from_slice(&p[i].to_le_bytes());
                } else {
                    bytes[at] = (p[i] * 255.0).round() as u8;
                }
            }
        }
        fg::PointCloud {
            point_stride: stride as u32,
            fields: fields
                .iter()
                .map(|&(name, offset, is_f32)| fg::PackedElementField {
                    name: name.into(),
                    offset,
                    r#type: if is_f32 {
                        NumericType::Float32
                    } else {
                        NumericType::Uint8
                    } as i32,
                })
                .collect(),
            data: data.into(),
            ..Default::default()
        }
    }

    #[test]
    fn points_read_through_the_fields_in_the_packed_and_the_older_layout() {
        let points = [[1.5, -2.25, 0.125, 1.0], [-80.0, 3.0e-3, -1.75, 0.67]];
        let xyz: Vec<[f32; 3]> = points.iter().map(|p| [p[0], p[1], p[2]]).collect();
        let packed = [
            ("x", 0, true),
            ("y", 4, true),
            ("z", 8, true),
            ("intensity", 12, false),
        ];
        assert_eq!(cloud_xyz(&cloud(&points, &packed, 13)).unwrap(), xyz);
        let older = [
            ("x", 0, true),
            ("y", 4, true),
            ("z", 8, true),
            ("intensity", 12, true),
        ];
        assert_eq!(cloud_xyz(&cloud(&points, &older, 16)).unwrap(), xyz);
        // Fields in another order are found by name.
        let shuffled = [
            ("intensity", 0, false),
            ("z", 1, true),
            ("x", 5, true),
            ("y", 9, true),
        ];
        let reordered: Vec<[f32; 4]> = points.iter().map(|p| [p[3], p[2], p[0], p[1]]).collect();
        assert_eq!(cloud_xyz(&cloud(&reordered, &shuffled, 13)).unwrap(), xyz);
        assert_eq!(
            cloud_xyz(&cloud(&points, &packed[1..], 13)),
            Err(CloudError::NoField("x"))
        );
        let mut short = cloud(&points, &packed, 13);
        short.point_stride = 11;
        assert_eq!(cloud_xyz(&short), Err(CloudError::Stride(11)));
    }

    #[test]
    fn every_topic_decodes_to_its_own_variant_and_bad_bytes_name_the_topic() {
        let state = mv::EgoState {
            speed_mps: 3.5,
            ..Default::default()
        };
        let bytes = state.encode_to_vec();
        assert_eq!(
            decode(Topic::EgoState, 7, &bytes).unwrap(),
            Message::EgoState(state)
        );
        // A truncated varint: every topic's type refuses it, naming topic and time.
        for topic in Topic::ALL {
            let e = decode(topic, 42, &[0x08, 0xFF]).unwrap_err();
            assert_eq!(e.topic, topic);
            assert!(
                e.to_string()
                    .starts_with(&format!("message on {topic} at 42 ns does not decode")),
                "{e}"
            );
        }
    }

    #[test]
    fn missing_messages_say_what_and_when() {
        let once = require(None::<u8>, Topic::VehiclePhysics).unwrap_err();
        assert_eq!(
            once.to_string(),
            "no /vehicle/physics message (not an mvcollect episode?)"
        );
        let at = require_at(None::<u8>, Topic::RouteTarget, 50_000_000).unwrap_err();
        assert_eq!(at.to_string(), "no /route/target at 50000000 ns");
        assert_eq!(require_at(Some(3), Topic::RouteTarget, 0), Ok(3));
    }

    #[test]
    fn an_episodes_vehicle_is_read_from_its_physics_message_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.mcap");
        crate::fixture::write_episode(&path, "vehicle.tesla.cybertruck", &Default::default());
        let vehicle = read_vehicle(&path).unwrap();
        assert_eq!(vehicle.profile.id, "vehicle.tesla.cybertruck");
        assert_eq!(vehicle.message.id, "vehicle.tesla.cybertruck");
        let v = vehicle.vector(PhysicsLayout::default(), &path).unwrap();
        assert_eq!(v.values, vehicle.message.physics_vector);

        let no_physics = dir.path().join("bare.mcap");
        crate::fixture::write_episode(
            &no_physics,
            "vehicle.tesla.cybertruck",
            &crate::fixture::Options {
                physics: false,
                ..Default::default()
            },
        );
        let e = read_vehicle(&no_physics).unwrap_err().to_string();
        assert!(
            e.contains("bare.mcap") && e.contains("no /vehicle/physics"),
            "{e}"
        );
    }
}
