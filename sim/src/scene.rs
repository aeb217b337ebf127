//! What the simulation reads out of the traffic around the ego each step: the ego's box, the
//! vehicles near it and the signals on its route, in our conventions (box centre, yaw
//! counter-clockwise from +x). The traffic adapter fills these; dynamics, the expert,
//! infractions and sensors read them.

use serde::{Deserialize, Serialize};

use crate::geometry::Vec2;
use crate::pose::Pose2;
use crate::road_map::SignalRef;
use crate::route::VehicleClass;

/// The ego as SUMO sees it: its box and its vehicle class.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EgoShape {
    pub length_m: f64,
    pub width_m: f64,
    pub height_m: f64,
    #[serde(default)]
    pub vclass: VehicleClass,
}

/// What a road user near the ego is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActorKind {
    #[default]
    Vehicle,
    Pedestrian,
}

/// A road user near the ego (a vehicle or a pedestrian), in our conventions (box centre, yaw
/// counter-clockwise from +x). A pedestrian's box is its SUMO type's footprint, and it has no
/// acceleration or lights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NearbyActor {
    #[serde(default)]
    pub kind: ActorKind,
    pub id: String,
    pub type_id: String,
    pub lane_id: String,
    pub pose: Pose2,
    pub speed_mps: f64,
    pub accel_mps2: f64,
    pub length_m: f64,
    pub width_m: f64,
    pub height_m: f64,
    pub braking: bool,
    pub blinker_left: bool,
    pub blinker_right: bool,
}

/// What a signal shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum LightState {
    Red,
    RedYellow,
    Yellow,
    Green,
    Off,
}

impl LightState {
    /// Parses one character of SUMO's state string.
    pub fn from_sumo(c: char) -> LightState {
        match c {
            'r' | 'R' | 's' => LightState::Red,
            'u' => LightState::RedYellow,
            'y' | 'Y' => LightState::Yellow,
            'g' | 'G' => LightState::Green,
            _ => LightState::Off,
        }
    }
}

/// A signal on the ego route and what it shows now.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RouteSignalState {
    pub signal: SignalRef,
    pub stop_s_m: f64,
    pub state: LightState,
}

/// The kinds of scenario event (`mvdata_traffic::scenarios`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// The ego's leader brakes hard to a stop.
    HardBraking,
    /// A vehicle from the lane beside changes into the ego's just ahead of it.
    CutIn,
    /// A vehicle runs its red light into the junction the ego crosses on green.
    RedLightRunner,
    /// A pedestrian steps into the road from the kerb ahead of the ego.
    PedestrianSteppingOut,
}

impl ScenarioKind {
    pub const ALL: [ScenarioKind; 4] = [
        ScenarioKind::HardBraking,
        ScenarioKind::CutIn,
        ScenarioKind::RedLightRunner,
        ScenarioKind::PedestrianSteppingOut,
    ];

    /// The snake-case name (as in JSON and the episode files).
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::HardBraking => "hard_braking",
            ScenarioKind::CutIn => "cut_in",
            ScenarioKind::RedLightRunner => "red_light_runner",
            ScenarioKind::PedestrianSteppingOut => "pedestrian_stepping_out",
        }
    }
}

/// A scenario event as it started: when, which kind, the road user it is made of and where
/// that one was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScenarioEvent {
    pub time_s: f64,
    pub kind: ScenarioKind,
    pub actor_id: String,
    pub position: Vec2,
}
