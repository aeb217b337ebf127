//! The plan: one job per vehicle x route, each fully described (profile, town, seeds, lengths),
//! so any machine can run any part of it and get the same file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use mvdata_schemas::VehicleProfile;
use mvdata_sim::{RouteError, RouteRequest, plan_route};
use mvdata_traffic::scenarios::ScenarioSettings;
use mvdata_traffic::{Sumo, SumoConfig, Town, TrafficError};

use crate::episode::{EpisodeConfig, ego_class};
use crate::record::recorder::EpisodeMeta;
use mvdata_sim::infractions::EpisodeLimits;
use mvdata_sim::sensors::rig::RigConfig;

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
    /// Pedestrians (absent in plans written before them: none).
    #[serde(default)]
    pub pedestrians: usize,
    /// Background vehicles per lane-km and pedestrians per sidewalk-km at most (absent in
    /// plans written before the cap: 0, none).
    #[serde(default)]
    pub max_per_km: f64,
    /// Background road users live within this radius of the ego, m (absent in plans written
    /// before the option: 0, over the whole town).
    #[serde(default)]
    pub traffic_radius_m: f64,
    /// Scenario events per minute (absent in plans written before them: none).
    #[serde(default)]
    pub scenario_rate_per_min: f64,
    pub blocked_after_s: f64,
    /// Record TransFuser++'s augmented camera (absent in plans written before it: yes).
    #[serde(default = "yes")]
    pub augmented_camera: bool,
    /// The camera's exposure and noise augmentation (absent in plans written before it: no).
    #[serde(default)]
    pub camera_noise: bool,
    /// Record the cameras (absent in plans written before the option: yes).
    #[serde(default = "yes")]
    pub camera: bool,
}

fn yes() -> bool {
    true
}

impl EpisodeJob {
    /// The episode file, relative to the output directory.
    pub fn relative_path(&self) -> PathBuf {
        Path::new("episodes").join(format!("{}.mcap", self.episode))
    }

    /// The episode loop's configuration of this job on `net_file` (its town's network file):
    /// the one mapping from a job to an episode, for recording and evaluation workers alike.
    pub fn episode_config(&self, net_file: &Path) -> EpisodeConfig {
        EpisodeConfig {
            profile: self.profile.clone(),
            net_file: net_file.to_owned(),
            seed: self.seed,
            background_vehicles: self.traffic,
            pedestrians: self.pedestrians,
            max_per_km: self.max_per_km,
            traffic_radius_m: self.traffic_radius_m,
            scenarios: ScenarioSettings {
                rate_per_min: self.scenario_rate_per_min,
            },
            route_length_m: self.route_length_m,
            limits: EpisodeLimits {
                blocked_after_s: self.blocked_after_s,
                ..EpisodeLimits::default()
            },
        }
    }

    /// What identifies the episode in its file.
    pub fn meta(&self, net_file: &Path) -> EpisodeMeta {
        EpisodeMeta {
            episode: self.episode.clone(),
            town: self.town.name(),
            seed: self.seed,
            route_index: self.route_index,
            route_length_m: self.route_length_m,
            net_file: net_file.to_owned(),
        }
    }

    /// The sensors recorded: TransFuser++'s rig at the vehicle's mounts, with or without the
    /// augmented camera.
    pub fn rig_config(&self) -> RigConfig {
        RigConfig {
            augmented_camera: self.augmented_camera && self.camera,
            camera_noise: self.camera_noise,
            camera_on: self.camera,
            ..RigConfig::transfuser(&self.profile)
        }
    }

    /// The ego route this episode drives (its worker plans the same).
    pub fn route_request(&self) -> RouteRequest {
        RouteRequest {
            length_m: self.route_length_m,
            seed: self.seed,
            vclass: ego_class(&self.profile),
        }
    }
}

/// Why a plan is refused.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    #[error("town {town} ({}) could not be loaded to plan its routes", net.display())]
    Load {
        town: String,
        net: PathBuf,
        #[source]
        source: Box<TrafficError>,
    },
    #[error(
        "town {town} ({}) cannot host the route of episode {episode} ({length_m} m, vehicle class {vclass}; try a shorter --route-length-m or a larger net)",
        net.display()
    )]
    NoRoute {
        town: String,
        net: PathBuf,
        episode: String,
        length_m: f64,
        vclass: &'static str,
        #[source]
        source: RouteError,
    },
}

/// Refuses a plan that its town cannot host: every job's route is planned here, on the road
/// map SUMO reads from `net_file` (loaded once in this process), as its worker will plan it.
/// A net too small, too cut up or closed to a vehicle's class is an error naming the town and
/// the reason before any episode runs, never a failed episode.
pub fn check_routes(jobs: &[EpisodeJob], net_file: &Path) -> Result<(), PlanError> {
    let Some(first) = jobs.first() else {
        return Ok(());
    };
    let town = first.town.name();
    let load = |source| PlanError::Load {
        town: town.clone(),
        net: net_file.to_owned(),
        source: Box::new(source),
    };
    let mut sumo = Sumo::start(&SumoConfig::new(net_file, first.seed)).map_err(load)?;
    let map = mvdata_traffic::road_map::snapshot(&mut sumo);
    sumo.close().map_err(load)?;
    let map = map.map_err(load)?;
    for job in jobs {
        let request = job.route_request();
        plan_route(&map, request).map_err(|source| PlanError::NoRoute {
            town: town.clone(),
            net: net_file.to_owned(),
            episode: job.episode.clone(),
            length_m: request.length_m,
            vclass: request.vclass.sumo_name(),
            source,
        })?;
    }
    Ok(())
}

/// What a plan is made of besides its vehicles: the town, the routes and the episode settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSpec {
    pub town: Town,
    /// Routes per vehicle (route r is driven with seed `seed + r`, or with `distinct_routes`
    /// by the k-th vehicle with seed `seed + k * routes + r`).
    pub routes: usize,
    pub seed: u64,
    pub distinct_routes: bool,
    pub route_length_m: f64,
    /// Background vehicles.
    pub traffic: usize,
    /// Pedestrians.
    pub pedestrians: usize,
    /// Background vehicles per lane-km and pedestrians per sidewalk-km at most (0: no cap).
    pub max_per_km: f64,
    /// Background road users live within this radius of the ego (0: over the whole town), m.
    pub traffic_radius_m: f64,
    /// Scenario events per minute.
    pub scenario_rate_per_min: f64,
    pub blocked_after_s: f64,
    pub augmented_camera: bool,
    pub camera_noise: bool,
    pub camera: bool,
}

/// The jobs of a set of vehicles: every vehicle drives routes 0..routes, route r with seed
/// `seed + r` (so every vehicle meets the same routes and traffic), or with `distinct_routes`
/// the k-th vehicle with seed `seed + k * routes + r` (every episode a place of its own).
pub fn build_plan(profiles: &[VehicleProfile], spec: &PlanSpec) -> Vec<EpisodeJob> {
    let town = &spec.town;
    let town_name = town.name();
    let mut jobs = Vec::with_capacity(profiles.len() * spec.routes);
    for (k, profile) in profiles.iter().enumerate() {
        let first = if spec.distinct_routes {
            spec.seed + (k * spec.routes) as u64
        } else {
            spec.seed
        };
        for route_index in 0..spec.routes {
            let seed = first + route_index as u64;
            jobs.push(EpisodeJob {
                episode: format!(
                    "{}__{}__route{:03}__seed{}",
                    profile.id, town_name, route_index, seed
                ),
                profile: profile.clone(),
                town: town.clone(),
                route_index,
                seed,
                route_length_m: spec.route_length_m,
                traffic: spec.traffic,
                pedestrians: spec.pedestrians,
                max_per_km: spec.max_per_km,
                traffic_radius_m: spec.traffic_radius_m,
                scenario_rate_per_min: spec.scenario_rate_per_min,
                blocked_after_s: spec.blocked_after_s,
                augmented_camera: spec.augmented_camera,
                camera_noise: spec.camera_noise,
                camera: spec.camera,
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

/// A `--shard` value that is not I/N with 0 <= I < N.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not a shard: expected I/N with 0 <= I < N, e.g. 0/4")]
pub struct BadShard(pub String);

impl std::str::FromStr for Shard {
    type Err = BadShard;
    fn from_str(s: &str) -> Result<Self, BadShard> {
        let bad = || BadShard(s.to_owned());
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

#[cfg(test)]
mod tests {
    use super::*;
    use mvdata_traffic::TownSpec;

    fn spec(distinct_routes: bool) -> PlanSpec {
        PlanSpec {
            town: Town::Generated(TownSpec::Grid {
                junctions: 4,
                block_m: 100.0,
                lanes: 2,
            }),
            routes: 3,
            seed: 10,
            distinct_routes,
            route_length_m: 200.0,
            traffic: 10,
            pedestrians: 0,
            max_per_km: mvdata_traffic::DEFAULT_MAX_PER_KM,
            traffic_radius_m: mvdata_traffic::around::GRID_TOWN_RADIUS_M,
            scenario_rate_per_min: 0.0,
            blocked_after_s: 180.0,
            augmented_camera: false,
            camera_noise: false,
            camera: true,
        }
    }

    #[test]
    fn every_vehicle_drives_the_same_routes_or_with_distinct_routes_its_own() {
        let profiles = &mvdata_schemas::catalogue()[..2];
        let seeds = |jobs: &[EpisodeJob]| jobs.iter().map(|j| j.seed).collect::<Vec<_>>();
        let shared = build_plan(profiles, &spec(false));
        assert_eq!(seeds(&shared), [10, 11, 12, 10, 11, 12]);
        let distinct = build_plan(profiles, &spec(true));
        assert_eq!(seeds(&distinct), [10, 11, 12, 13, 14, 15]);
        assert!(distinct[4].episode.ends_with("__route001__seed14"));
        let names: std::collections::BTreeSet<&str> =
            distinct.iter().map(|j| j.episode.as_str()).collect();
        assert_eq!(names.len(), 6);
    }
}
