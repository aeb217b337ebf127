//! `mvprep export --format transfuser`: episodes in the on-disk layout of TransFuser++
//! (carla_garage), one folder per vehicle for MVAdapt (docs/transfuser-export.md). The root
//! holds only folders, as carla_garage's `config.initialize(root_dir=OUT)` walks it:
//!
//! ```text
//! OUT/<vehicle id>/Routes_<town>_Repetition0/<town>_route<r>_seed<seed>/
//!     rgb/  rgb_augmented/  semantics/  semantics_augmented/  depth/  depth_augmented/
//!     bev_semantics/  bev_semantics_augmented/  lidar/  measurements/  boxes/   (0000.* ...)
//!     results.json.gz  vehicle.json
//! ```
//!
//! Written into a temporary directory renamed at the end; an unusable episode is skipped and
//! reported (or fatal with `strict`), and its folder removed.

mod carla;
mod files;
mod route;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use rayon::prelude::*;
use serde::Serialize;
use serde_json::json;

pub use route::{BOX_RANGE_M, ExportError, RouteExport, export_route};

use mvdata_schemas::topics::Topic;

use crate::decode;

use crate::batch::{Skipped, pool};
use crate::select::{Filter, Selected, partial_dir, select};

/// What to export.
#[derive(Debug, Clone)]
pub struct ExportConfig {
    pub inputs: Vec<PathBuf>,
    pub out: PathBuf,
    pub filter: Filter,
    pub jobs: usize,
    pub strict: bool,
}

/// One exported route folder.
#[derive(Debug, Clone, Serialize)]
pub struct ExportedRoute {
    pub episode: String,
    pub vehicle: String,
    /// Relative to the output directory.
    pub path: String,
    pub frames: usize,
    pub lidar_points: u64,
    /// Recorded with the augmented camera (else the front camera stands in, unshifted).
    pub augmented_camera: bool,
}

/// What a run produced.
#[derive(Debug, Clone, Serialize)]
pub struct ExportReport {
    pub out: PathBuf,
    pub routes: Vec<ExportedRoute>,
    pub skipped: Vec<Skipped>,
}

/// The route folder of an episode, relative to the output directory. carla_garage trains on
/// repetitions 0 to `num_repetitions - 1` (3) only, so every sub root is repetition 0 and the
/// seed is in the route folder's name.
pub fn route_folder(s: &Selected) -> PathBuf {
    Path::new(&s.vehicle)
        .join(format!("Routes_{}_Repetition0", s.town))
        .join(format!(
            "{}_route{:03}_seed{}",
            s.town, s.route_index, s.seed
        ))
}

/// The vehicle's physics beside each route folder's data.
pub const VEHICLE_FILE: &str = "vehicle.json";

/// Runs the export.
pub fn run(config: &ExportConfig) -> Result<ExportReport> {
    if config.out.exists() {
        bail!(
            "{} already exists; choose another -o or remove it",
            config.out.display()
        );
    }
    let selected = select(&config.inputs, &config.filter)?;
    let tmp = partial_dir(&config.out)?;
    let result = export_all(config, &selected, &tmp);
    match result {
        Ok((routes, skipped)) => {
            fs_err::rename(&tmp, &config.out)?;
            Ok(ExportReport {
                out: config.out.clone(),
                routes,
                skipped,
            })
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            Err(e)
        }
    }
}

type Exported = (Vec<ExportedRoute>, Vec<Skipped>);

fn export_all(config: &ExportConfig, selected: &[Selected], root: &Path) -> Result<Exported> {
    let results: Vec<Result<RouteExport, ExportError>> = pool(config.jobs)?.install(|| {
        selected
            .par_iter()
            .map(|s| {
                let dir = root.join(route_folder(s));
                let r = export_route(&s.path, &dir).and_then(|done| {
                    let physics = decode::require(done.physics.as_ref(), Topic::VehiclePhysics)?;
                    let entry = serde_json::to_vec_pretty(&vehicle_entry(physics))
                        .expect("a JSON value serialises");
                    let p = dir.join(VEHICLE_FILE);
                    std::fs::write(&p, entry).map_err(|source| ExportError::Write {
                        path: p.clone(),
                        source,
                    })?;
                    Ok(done)
                });
                if r.is_err() {
                    let _ = std::fs::remove_dir_all(&dir);
                }
                r
            })
            .collect()
    });
    let mut routes = Vec::new();
    let mut skipped = Vec::new();
    let mut vehicles = BTreeSet::new();
    for (s, r) in selected.iter().zip(results) {
        match r {
            Ok(done) => {
                vehicles.insert(s.vehicle.clone());
                routes.push(ExportedRoute {
                    episode: s.episode.clone(),
                    vehicle: s.vehicle.clone(),
                    path: route_folder(s).to_string_lossy().into_owned(),
                    frames: done.frames,
                    lidar_points: done.lidar_points,
                    augmented_camera: done.augmented_camera,
                });
            }
            Err(error) if config.strict => bail!(
                "{}: {}",
                s.path.display(),
                mvdata_schemas::error_chain(&error)
            ),
            Err(error) => skipped.push(Skipped {
                path: s.path.display().to_string(),
                error: format!(
                    "{}: {}",
                    s.path.display(),
                    mvdata_schemas::error_chain(&error)
                ),
            }),
        }
    }
    // Vehicle folders whose every episode was skipped are left empty: remove them.
    for s in selected {
        let dir = root.join(&s.vehicle);
        if !vehicles.contains(&s.vehicle) && dir.exists() {
            fs_err::remove_dir_all(&dir)?;
        }
    }
    Ok((routes, skipped))
}

/// A route folder's `vehicle.json`: the full profile and its physics vector.
fn vehicle_entry(p: &mvdata_schemas::proto::mv::VehiclePhysics) -> serde_json::Value {
    let profile = mvdata_schemas::parse_profiles(&p.profile_toml, Topic::VehiclePhysics.as_str())
        .ok()
        .and_then(|v| v.into_iter().next());
    json!({
        "format": "mvdata-transfuser-export",
        "format_version": 2,
        "software": format!("mvprep {}", env!("CARGO_PKG_VERSION")),
        "id": p.id,
        "name": p.name,
        "role": p.role,
        "profile": profile,
        "profile_toml": p.profile_toml,
        "physics_vector": p.physics_vector,
        "physics_mask": p.physics_mask,
        "dimension_names": p.dimension_names,
        "torque_points": p.torque_points,
        "gears": p.gear_slots,
    })
}
