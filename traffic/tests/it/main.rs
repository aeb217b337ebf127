//! Tests of the traffic crate against the real SUMO (libsumo in-process). libsumo is one
//! simulation per process, so every test takes `sumo_lock()` first.

mod around;
mod episode;
mod errors;
mod imports;
mod real_nets;
mod town_cache;
mod towns;

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use mvdata_sim::VehicleClass;
use mvdata_sim::scene::EgoShape;
use mvdata_traffic::{SceneConfig, Town, TownSpec};

static SUMO: Mutex<()> = Mutex::new(());

/// Serialises the tests that load a simulation.
pub fn sumo_lock() -> MutexGuard<'static, ()> {
    SUMO.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// Where generated towns are cached for this test binary.
pub fn town_cache() -> &'static Path {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
}

pub fn grid_net() -> PathBuf {
    Town::Generated(TownSpec::default())
        .net_file(town_cache())
        .unwrap()
}

/// The Lincoln MKZ 2017's box, the TransFuser++ car.
pub const MKZ: EgoShape = EgoShape {
    length_m: 4.9017,
    width_m: 2.1283,
    height_m: 1.5107,
    vclass: VehicleClass::Passenger,
};

pub fn scene_config(seed: u64, background: usize, route_length_m: f64) -> SceneConfig {
    SceneConfig {
        net_file: grid_net(),
        seed,
        background_vehicles: background,
        pedestrians: 0,
        max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
        traffic_radius_m: 0.0,
        scenarios: mvdata_traffic::scenarios::ScenarioSettings { rate_per_min: 0.0 },
        route_length_m,
        ego: MKZ,
    }
}
