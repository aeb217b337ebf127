//! The driver interface: what a driver sees each step (`Observation`), what it answers
//! (`Control` and a `Plan`) and the `Driver` trait that the expert, a learned policy and a
//! test's scripted driver implement.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::creep::CreepState;
use crate::dynamics::{Control, VehicleState};
use crate::geometry::Vec2;
use crate::route::{EgoRoute, RoadOption};
use crate::route_tracker::RouteProgress;
use crate::scene::{NearbyActor, RouteSignalState};

/// What a driver sees each step.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// The 20 Hz step and its time, s.
    pub step: u64,
    pub time_s: f64,
    pub state: &'a VehicleState,
    pub route: &'a EgoRoute,
    pub progress: RouteProgress,
    pub nearby: &'a [NearbyActor],
    pub signals: &'a [RouteSignalState],
    /// Every traffic light's SUMO state string by id, when the driver asked for them
    /// ([`Driver::wants_lights`]; sensors draw the lamps).
    pub lights: Option<&'a BTreeMap<String, String>>,
}

/// One point of the plan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanPoint {
    pub position: Vec2,
    pub speed_mps: f64,
}

/// The expert's plan for this step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    pub path: Vec<PlanPoint>,
    pub target_speed_mps: f64,
    /// The pure-pursuit aim point.
    pub aim_point: Vec2,
    pub command: RoadOption,
    pub in_junction: bool,
    pub vehicle_hazard: bool,
    pub light_hazard: bool,
    /// A pedestrian stands or walks in the ego's path ahead: it stops short of them.
    #[serde(default)]
    pub walker_hazard: bool,
    /// Id of the leader the gap is kept to, if any.
    pub leader: Option<String>,
    /// The road user the plan stops for, if a hazard names one: the pedestrian in the path,
    /// else the vehicle the forecast meets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocker: Option<String>,
    /// What a learned policy answered, when one drives (`/policy/action`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy: Option<PolicyStep>,
}

/// A learned policy's answer as the step used it (ego frame of this step).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyStep {
    /// The policy was asked at this step (else its last answer is held).
    pub fresh: bool,
    pub waypoints_ego_m: Vec<Vec2>,
    pub target_speed_mps: Option<f64>,
    /// Controls the policy gave itself, instead of the waypoint controller's.
    pub control: Option<Control>,
    pub desired_speed_mps: f64,
    pub aim_ego_m: Vec2,
    /// What TransFuser++'s restart after standing did ([`crate::creep`]).
    pub creep: CreepState,
}

/// Why a driver could not choose a control (a learned policy that failed).
pub type DriveError = Box<dyn std::error::Error + Send + Sync>;

/// Anything that drives the ego: the expert, a learned policy, or a scripted driver in a test.
pub trait Driver {
    /// Whether `drive` at `step` needs every traffic light's state ([`Observation::lights`]):
    /// a driver with sensors does; the expert reads only its route's signals.
    fn wants_lights(&self, _step: u64) -> bool {
        false
    }

    fn drive(&mut self, obs: &Observation<'_>) -> Result<(Control, Plan), DriveError>;
}
