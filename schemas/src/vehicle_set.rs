//! `--vehicle-set` values: `catalogue`, `train`, `holdout`, `sampled:N[@SEED]`, `wide:N[@SEED]`,
//! `ids:ID,...` (catalogue vehicles by id) or a TOML file.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use crate::catalogue::{catalogue, catalogue_vehicle, read_profiles};
use crate::error::{ProfileError, Result};
use crate::profile::{Role, VehicleProfile};
use crate::sampler::sample_vehicles;
use crate::wide::sample_wide;

/// A set of vehicle profiles to collect or list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum VehicleSet {
    /// All 30 catalogue cars.
    Catalogue,
    /// The catalogue cars whose role is `train`.
    Train,
    /// The catalogue cars whose role is `holdout`.
    Holdout,
    /// `count` vehicles sampled around the train cars with a seed (default 0).
    Sampled { count: usize, seed: u64 },
    /// `count` vehicles of the wide family, spanning the catalogue in every dimension
    /// (`crate::wide`), with a seed (default 0).
    Wide { count: usize, seed: u64 },
    /// Catalogue vehicles by id, in the given order (`ids:vehicle.a,vehicle.b`).
    Ids(Vec<String>),
    /// The profiles of a user's TOML file.
    File(PathBuf),
}

impl FromStr for VehicleSet {
    type Err = ProfileError;

    fn from_str(s: &str) -> Result<Self> {
        let unknown = || ProfileError::UnknownSet(s.to_owned());
        Ok(match s {
            "catalogue" => VehicleSet::Catalogue,
            "train" => VehicleSet::Train,
            "holdout" => VehicleSet::Holdout,
            _ => {
                let count_seed = |spec: &str| -> Result<(usize, u64)> {
                    let (count, seed) = match spec.split_once('@') {
                        Some((n, seed)) => (n, seed.parse().map_err(|_| unknown())?),
                        None => (spec, 0),
                    };
                    match count.parse() {
                        Ok(count) if count > 0 => Ok((count, seed)),
                        _ => Err(unknown()),
                    }
                };
                if let Some(spec) = s.strip_prefix("sampled:") {
                    let (count, seed) = count_seed(spec)?;
                    VehicleSet::Sampled { count, seed }
                } else if let Some(spec) = s.strip_prefix("wide:") {
                    let (count, seed) = count_seed(spec)?;
                    VehicleSet::Wide { count, seed }
                } else if let Some(list) = s.strip_prefix("ids:") {
                    let ids: Vec<String> = list
                        .split(',')
                        .map(str::trim)
                        .filter(|id| !id.is_empty())
                        .map(str::to_owned)
                        .collect();
                    if ids.is_empty() {
                        return Err(unknown());
                    }
                    VehicleSet::Ids(ids)
                } else if s.ends_with(".toml") || std::path::Path::new(s).is_file() {
                    VehicleSet::File(PathBuf::from(s))
                } else {
                    return Err(unknown());
                }
            }
        })
    }
}

impl fmt::Display for VehicleSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            VehicleSet::Catalogue => f.write_str("catalogue"),
            VehicleSet::Train => f.write_str("train"),
            VehicleSet::Holdout => f.write_str("holdout"),
            VehicleSet::Sampled { count, seed } => write!(f, "sampled:{count}@{seed}"),
            VehicleSet::Wide { count, seed } => write!(f, "wide:{count}@{seed}"),
            VehicleSet::Ids(ids) => write!(f, "ids:{}", ids.join(",")),
            VehicleSet::File(path) => write!(f, "{}", path.display()),
        }
    }
}

impl VehicleSet {
    /// The profiles of the set, in a stable order.
    pub fn resolve(&self) -> Result<Vec<VehicleProfile>> {
        let with_role = |role| {
            catalogue()
                .iter()
                .filter(|p| p.role == role)
                .cloned()
                .collect()
        };
        match self {
            VehicleSet::Catalogue => Ok(catalogue().to_vec()),
            VehicleSet::Train => Ok(with_role(Role::Train)),
            VehicleSet::Holdout => Ok(with_role(Role::Holdout)),
            VehicleSet::Sampled { count, seed } => sample_vehicles(*count, *seed),
            VehicleSet::Wide { count, seed } => sample_wide(*count, *seed),
            VehicleSet::Ids(ids) => ids
                .iter()
                .map(|id| {
                    catalogue_vehicle(id)
                        .cloned()
                        .ok_or_else(|| ProfileError::UnknownVehicle(id.clone()))
                })
                .collect(),
            VehicleSet::File(path) => read_profiles(path),
        }
    }
}
