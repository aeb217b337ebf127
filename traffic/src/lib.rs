//! SUMO in-process through libsumo: generated and imported towns, background traffic, traffic
//! lights and the ego vehicle moved to externally computed poses. It is the adapter that fills
//! the simulation core's types (`mvdata_sim`: the road map, the ego route, what is read out of
//! the traffic each step) from SUMO. The only crate of the workspace with FFI (`ffi`);
//! everything above it is safe Rust.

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
pub mod jams;
pub mod signal_timing;
pub mod speed_limits;
pub mod tools;
pub mod town;
mod town_cache;
pub use town::{Town, TownSpec};
pub mod around;
pub mod background;
mod drift;
pub mod net_check;
pub mod parking_links;
pub mod pedestrians;
pub mod road_map;
pub mod scenarios;
pub mod scene;
pub mod walks;
pub mod yielding;
pub use scene::{DEFAULT_MAX_PER_KM, Fleet, SceneConfig, TrafficScene};
