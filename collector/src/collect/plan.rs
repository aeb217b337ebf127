//! The plan: one job per vehicle x route, each fully described (profile, town, seeds, lengths),
//! so any machine can run any part of it and get the same file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use mvdata_schemas::VehicleProfile;
use mvdata_traffic::Town;

use crate::cli::{SensorArgs, WorldArgs};

/// One episode to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeJob {
    /// Unique, file-name-safe id: `{vehicle}__{town}__route{r:03}__seed{seed}`.
    pub episode: String,
    pub profile: VehicleProfile,
    pub town: Town,
    pub route_index: usize,
    /// Seed of the route, the traffic and SUMO.
    pub seed: u64,
    pub route_length_m: f64,
    pub traffic: usize,
    pub blocked_after_s: f64,
    /// Record TransFuser++'s augmented camera (absent in plans written before it: yes).
    #[serde(default = "yes")]
    pub augmented_camera: bool,
}

fn yes() -> bool {
    true
}

impl EpisodeJob {
    /// The episode file, relative to the output directory.
    pub fn relative_path(&self) -> PathBuf {
        Path::new("episodes").join(format!("{}.mcap", self.episode))
    }
}

/// The jobs of a set of vehicles: every vehicle drives routes 0..routes, route r with seed
/// `seed + r` (so every vehicle meets the same routes and traffic).
pub fn build_plan(
    profiles: &[VehicleProfile],
    world: &WorldArgs,
    sensors: SensorArgs,
) -> Vec<EpisodeJob> {
    let town = world.town();
    let town_name = town.name();
    let mut jobs = Vec::with_capacity(profiles.len() * world.routes);
    for profile in profiles {
        for route_index in 0..world.routes {
            let seed = world.seed + route_index as u64;
            jobs.push(EpisodeJob {
                episode: format!(
                    "{}__{}__route{:03}__seed{}",
                    profile.id, town_name, route_index, seed
                ),
                profile: profile.clone(),
                town: town.clone(),
                route_index,
                seed,
                route_length_m: world.route_length_m,
                traffic: world.traffic,
                blocked_after_s: world.blocked_after_s,
                augmented_camera: !sensors.no_augmented_camera,
            });
        }
    }
    jobs
}

/// A `--shard I/N` value: the I-th (0-based) of N disjoint parts of a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a shard: expected I/N with 0 <= I < N, e.g. 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) =
            (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// Job k belongs to shard k mod N.
    pub fn select<T: Clone>(&self, jobs: &[T]) -> Vec<T> {
        jobs.iter()
            .enumerate()
            .filter(|(k, _)| k % self.count == self.index)
            .map(|(_, j)| j.clone())
            .collect()
    }
}
