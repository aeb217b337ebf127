//! The simulation core in plain Rust, with no FFI and no SUMO:
//! - the world model: geometry, poses, the road map, ego routes, what is read out of the
//!   traffic each step (`scene`) and the step length;
//! - the ego on it: its dynamics, speed and waypoint controllers, the expert driver,
//!   infractions and the sensors (camera, LiDAR, BEV).
//!
//! The traffic crate is the libsumo adapter that fills the world model's types; the collector
//! runs the episode loop. Everything here builds and tests without SUMO.

pub mod boxes;
pub mod capability;
pub mod controller;
pub mod creep;
pub mod driver;
pub mod dynamics;
pub mod error;
pub mod expert;
pub mod geometry;
pub mod infractions;
pub mod lane_paths;
pub mod parked;
pub mod pose;
pub mod privileged;
pub mod probe;
pub mod road_map;
pub mod route;
pub mod route_tracker;
pub mod scene;
pub mod sensors;
pub mod standing;
pub mod waypoint_controller;

pub use error::RouteError;
pub use geometry::Vec2;
pub use pose::Pose2;
pub use road_map::RoadMap;
pub use route::{EgoRoute, RouteRequest, VehicleClass, plan_route};
pub use scene::{
    ActorKind, EgoShape, LightState, NearbyActor, RouteSignalState, ScenarioEvent, ScenarioKind,
};

/// Step length of the whole pipeline (20 Hz, as TransFuser++ and the CARLA leaderboard).
pub const STEP_LENGTH_S: f64 = 0.05;
