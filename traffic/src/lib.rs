//! SUMO in-process through libsumo: generated towns, background traffic, traffic lights, the
//! ego vehicle moved to externally computed poses, and a plain-Rust road map snapshot.
//! The only crate of the workspace with FFI (`ffi`); everything above it is safe Rust.

#[expect(
    unsafe_code,
    reason = "the cxx bridge to libsumo; see the SAFETY note in ffi.rs"
)]
mod ffi;

pub mod error;
pub use error::{Result, TrafficError};
pub mod sumo;
pub use sumo::{Sumo, SumoConfig};
pub mod import;
pub mod signal_timing;
pub mod speed_limits;
pub mod town;
pub use town::{Town, TownSpec};
pub mod geometry;
pub mod net_check;
pub mod road_map;
pub use road_map::RoadMap;
pub mod route;
pub use route::{EgoRoute, RouteRequest, VehicleClass, plan_route};
pub mod background;
pub mod ego;
pub mod scene;
pub use ego::Pose2;
pub use scene::{NearbyVehicle, SceneConfig, TrafficScene};
