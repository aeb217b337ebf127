//! Shared data definitions of mvdata: vehicle physics profiles, the CARLA 0.9.12 catalogue,
//! vehicle sets and the layout of the physics vector that conditions the driving model.
//!
//! Every other crate takes these types from here; nothing else defines what crosses a file
//! boundary.

pub mod array;
pub mod bev;
pub mod carla;
pub mod catalogue;
pub mod coverage;
pub mod error;
#[cfg(feature = "clap")]
pub mod layout_args;
pub mod manifest;
pub mod performance;
pub mod physics_bounds;
pub mod physics_vector;
pub mod privileged;
pub mod profile;
pub mod proto;
pub mod sampler;
pub mod topics;
pub mod vehicle_set;
pub mod wide;

pub use array::Array;
pub use catalogue::{catalogue, catalogue_vehicle, parse_profiles, read_profiles};
pub use error::{ProfileError, Result, chain as error_chain};
pub use manifest::{EpisodeStatus, ManifestEntry};
pub use physics_vector::{PhysicsLayout, PhysicsVector};
pub use profile::{Extent, Gear, Role, SensorMounts, SteerPoint, TorquePoint, VehicleProfile};
pub use vehicle_set::VehicleSet;
