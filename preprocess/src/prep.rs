//! `mvprep shards`: selects episodes from one or more `mvcollect` outputs, splits them
//! (train, val, holdout), builds samples with waypoint labels and normalised physics, and writes
//! shards, `index.json` and `stats.json` into a temporary directory renamed at the end.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};

use mvdata_schemas::bev::{BEV_CELLS, BEV_CHANNELS};
use mvdata_schemas::{PhysicsLayout, Role};

use crate::batch::{Skipped, pool};
use crate::decode::PhysicsError;
use crate::index::{
    BalanceIndex, DatasetIndex, DatasetStats, FORMAT, FORMAT_VERSION, LabelsIndex, MinMax,
    PhysicsIndex, SampleStats, Split, SplitIndex, SplitStats, write_json,
};

use crate::episode::{EpisodeError, Wanted, stream_episode};
use crate::labels::{LabelConfig, waypoints};
use crate::mcap_io::{FileSource, Source};
use crate::ordered::for_each_in_order;
use crate::physics::Bounds;
use crate::sample::{Array, Sample};
use crate::select::{Filter, Selected, partial_dir, select};
use crate::shard::{ShardInfo, ShardWriter, compress};

/// What to build.
#[derive(Debug, Clone)]
pub struct PrepConfig {
    pub inputs: Vec<PathBuf>,
    pub out: PathBuf,
    /// Which episodes of the inputs' manifests.
    pub filter: Filter,
    pub max_frames: Option<usize>,
    /// Standing samples are thinned to at most this share of each episode's samples.
    pub max_standing_share: Option<f64>,
    pub val_fraction: f64,
    pub holdout: Option<Vec<String>>,
    pub labels: LabelConfig,
    pub layout: PhysicsLayout,
    pub bounds_file: Option<PathBuf>,
    pub shard_size_mb: f64,
    pub jobs: usize,
    pub strict: bool,
    pub wanted: Wanted,
}

/// What a run produced.
#[derive(Debug, Clone, Serialize)]
pub struct PrepReport {
    pub out: PathBuf,
    pub samples: BTreeMap<String, u64>,
    pub episodes: BTreeMap<String, usize>,
    pub skipped: Vec<Skipped>,
    pub input_bytes: u64,
}

/// A vehicle's physics, from its episodes' physics message.
#[derive(Debug, Clone)]
struct VehiclePhysics {
    role: Role,
    raw: Vec<f64>,
    mask: Vec<u32>,
}

/// A fraction in [0, 1) from an episode name (stable across runs and machines).
fn unit_hash(name: &str) -> f64 {
    let d = Sha256::digest(name.as_bytes());
    u64::from_le_bytes(d[..8].try_into().expect("8 bytes")) as f64 / 2f64.powi(64)
}

/// The physics of an episode: its profile re-laid out for the requested layout.
fn episode_physics(
    path: &Path,
    layout: PhysicsLayout,
) -> Result<(String, VehiclePhysics), PhysicsError> {
    let vehicle = crate::decode::read_vehicle(path)?;
    let v = vehicle.vector(layout, path)?;
    Ok((
        vehicle.message.id,
        VehiclePhysics {
            role: vehicle.profile.role,
            raw: v.values,
            mask: v.mask.iter().map(|m| *m as u32).collect(),
        },
    ))
}

/// The samples of one episode, compressed, with their statistics and the file's size.
struct EpisodeSamples {
    frames: Vec<Vec<u8>>,
    stats: EpisodeStats,
    input_bytes: u64,
}

/// Streams one episode into compressed samples (on the calling thread; only the frames of the
/// label horizon are held, the samples compressed as soon as their labels are known).
fn episode_samples(
    config: &PrepConfig,
    selected: &Selected,
    physics: &VehiclePhysics,
    bounds: &Bounds,
) -> Result<EpisodeSamples, EpisodeError> {
    let labels = &config.labels;
    let (normalized, outside) = bounds.normalize(&physics.raw, &physics.mask);
    let d = physics.raw.len() as u32;
    let physics_mask: Vec<u8> = physics.mask.iter().map(|m| *m as u8).collect();
    let source = FileSource::open(&selected.path).map_err(|e| EpisodeError {
        path: selected.path.clone(),
        what: format!("cannot read: {e}"),
    })?;
    let horizon_s = labels.pred_len as f64 * labels.wp_interval_s;
    // Each sample with its final waypoint and speed, for the statistics of those kept.
    let mut frames = Vec::new();
    let mut kinds: Vec<([f32; 2], f32)> = Vec::new();
    stream_episode(
        &source,
        &selected.path,
        config.wanted,
        horizon_s,
        &mut |frame, poses| {
            if frame.time_s < labels.skip_first_s - 1e-9 {
                return Ok(());
            }
            let Some(wps) = waypoints(poses, frame.time_s, labels) else {
                return Ok(());
            };
            let (w, h) = frame.image_size;
            let sample = Sample {
                rgb_jpeg: frame.rgb_jpeg,
                lidar_bev: Array::u8(
                    &[BEV_CHANNELS as u32, BEV_CELLS as u32, BEV_CELLS as u32],
                    frame.bev,
                ),
                waypoints: Array::f32(&[labels.pred_len as u32, 2], wps.iter().flatten().copied()),
                target_point: Array::f32(&[2], frame.target_point),
                command: frame.command,
                speed: frame.speed_mps,
                control: Array::f32(&[3], frame.control),
                physics: Array::f32(&[d], normalized.iter().copied()),
                physics_mask: Array::u8(&[d], physics_mask.clone()),
                physics_raw: Array::f32(&[d], physics.raw.iter().map(|v| *v as f32)),
                vehicle: selected.vehicle.clone(),
                episode: selected.episode.clone(),
                frame: frame.index as u32,
                time_s: frame.time_s,
                depth: frame.depth.map(|data| Array {
                    dtype: "float32".into(),
                    shape: vec![h, w],
                    data,
                }),
                semantic: frame.semantic.map(|data| Array::u8(&[h, w], data)),
                light_state: None,
                light_distance_m: None,
                actors: None,
                actors_mask: None,
                route: None,
                speed_limit_mps: None,
            }
            .with_privileged(frame.privileged);
            frames.push(compress(&sample));
            kinds.push((wps.last().copied().unwrap_or([0.0, 0.0]), frame.speed_mps));
            Ok(())
        },
    )?;
    let standing: Vec<bool> = kinds.iter().map(|(_, v)| is_standing(*v)).collect();
    let keep = config
        .max_standing_share
        .map_or_else(|| vec![true; frames.len()], |s| thin_standing(&standing, s));
    let mut stats = EpisodeStats::default();
    let mut kept_frames = Vec::with_capacity(frames.len());
    for ((frame, (wp, speed)), keep) in frames.into_iter().zip(kinds).zip(keep) {
        if keep {
            stats.add(wp, speed);
            kept_frames.push(frame);
        }
    }
    let frames = kept_frames;
    stats.physics_outside = if frames.is_empty() { 0 } else { outside };
    Ok(EpisodeSamples {
        frames,
        stats,
        input_bytes: source.size(),
    })
}

/// A sample is standing below this speed, m/s (TransFuser++'s stuck-vehicle threshold).
pub const STANDING_BELOW_MPS: f32 = 0.1;

fn is_standing(speed_mps: f32) -> bool {
    speed_mps < STANDING_BELOW_MPS
}

/// Which samples to keep so that standing ones are at most `max_share` of those kept: all
/// moving ones, and the standing ones evenly spread (deterministic: the same samples for any
/// number of workers).
pub fn thin_standing(standing: &[bool], max_share: f64) -> Vec<bool> {
    let total_standing = standing.iter().filter(|s| **s).count();
    let moving = standing.len() - total_standing;
    // s / (m + s) <= share  <=>  s <= share / (1 - share) m.
    let allowed = if max_share >= 1.0 {
        total_standing
    } else {
        ((max_share / (1.0 - max_share)) * moving as f64 + 1e-9).floor() as usize
    }
    .min(total_standing);
    let mut j = 0usize;
    standing
        .iter()
        .map(|&s| {
            if !s {
                return true;
            }
            // Keep the j-th standing sample when the running quota steps up.
            let keep = (j + 1) * allowed / total_standing > j * allowed / total_standing;
            j += 1;
            keep
        })
        .collect()
}

#[derive(Debug, Clone, Default)]
struct EpisodeStats {
    samples: u64,
    last_wp_sum: [f64; 2],
    last_wp_min: [f64; 2],
    last_wp_max: [f64; 2],
    speed_sum: f64,
    speed_max: f64,
    standing: u64,
    physics_outside: usize,
}

impl EpisodeStats {
    fn add(&mut self, wp: [f32; 2], speed: f32) {
        if self.samples == 0 {
            self.last_wp_min = [f64::INFINITY; 2];
            self.last_wp_max = [f64::NEG_INFINITY; 2];
        }
        self.samples += 1;
        for (i, &w) in wp.iter().enumerate() {
            let w = f64::from(w);
            self.last_wp_sum[i] += w;
            self.last_wp_min[i] = self.last_wp_min[i].min(w);
            self.last_wp_max[i] = self.last_wp_max[i].max(w);
        }
        self.speed_sum += speed as f64;
        self.speed_max = self.speed_max.max(speed as f64);
        self.standing += u64::from(is_standing(speed));
    }

    fn merge(&mut self, o: &EpisodeStats) {
        if o.samples == 0 {
            return;
        }
        if self.samples == 0 {
            self.last_wp_min = o.last_wp_min;
            self.last_wp_max = o.last_wp_max;
        }
        self.samples += o.samples;
        for i in 0..2 {
            self.last_wp_sum[i] += o.last_wp_sum[i];
            self.last_wp_min[i] = self.last_wp_min[i].min(o.last_wp_min[i]);
            self.last_wp_max[i] = self.last_wp_max[i].max(o.last_wp_max[i]);
        }
        self.speed_sum += o.speed_sum;
        self.speed_max = self.speed_max.max(o.speed_max);
        self.standing += o.standing;
        self.physics_outside += o.physics_outside;
    }

    fn summary(&self) -> SampleStats {
        let n = self.samples.max(1) as f64;
        let any = self.samples > 0;
        SampleStats {
            samples: self.samples,
            final_waypoint_mean_m: [self.last_wp_sum[0] / n, self.last_wp_sum[1] / n],
            final_waypoint_min_m: any.then_some(self.last_wp_min),
            final_waypoint_max_m: any.then_some(self.last_wp_max),
            speed_mean_mps: self.speed_sum / n,
            speed_max_mps: self.speed_max,
            standing_share: self.standing as f64 / n,
        }
    }
}

/// Builds the dataset.
pub fn run(config: &PrepConfig) -> Result<PrepReport> {
    if config.out.exists() {
        bail!(
            "{} already exists; choose another -o or remove it",
            config.out.display()
        );
    }
    // 1. Episodes from the manifests.
    let selected = select(&config.inputs, &config.filter)?;

    // 2. Each episode's physics (the first message: cheap), checking every file on the way.
    let mut skipped: Vec<Skipped> = Vec::new();
    let physics: Vec<Result<(String, VehiclePhysics), PhysicsError>> =
        pool(config.jobs)?.install(|| {
            selected
                .par_iter()
                .map(|s| episode_physics(&s.path, config.layout))
                .collect()
        });
    let mut vehicles: BTreeMap<String, VehiclePhysics> = BTreeMap::new();
    let mut usable = Vec::new();
    for (s, p) in selected.into_iter().zip(physics) {
        match p {
            Ok((id, phys)) => {
                vehicles.entry(id.clone()).or_insert(phys);
                usable.push((s, id));
            }
            Err(error) if config.strict => return Err(error.into()),
            Err(error) => skipped.push(Skipped {
                path: s.path.display().to_string(),
                error: mvdata_schemas::error_chain(&error),
            }),
        }
    }

    // 3. Splits and normalisation bounds (over the train vehicles).
    let is_holdout = |v: &str| match &config.holdout {
        Some(ids) => ids.iter().any(|i| i == v),
        None => vehicles.get(v).is_some_and(|p| p.role == Role::Holdout),
    };
    // A train vehicle whose episodes would all go to val keeps the one least like val (the
    // highest hash) in train: every train vehicle has training data.
    let mut least_val: BTreeMap<&str, (&str, f64, bool)> = BTreeMap::new();
    for (s, _) in &usable {
        let hash = unit_hash(&s.episode);
        let entry =
            least_val
                .entry(s.vehicle.as_str())
                .or_insert((s.episode.as_str(), hash, false));
        entry.2 |= hash >= config.val_fraction;
        if hash > entry.1 {
            (entry.0, entry.1) = (s.episode.as_str(), hash);
        }
    }
    let kept_in_train: BTreeSet<String> = least_val
        .values()
        .filter(|(_, _, has_train)| !has_train)
        .map(|(episode, ..)| episode.to_string())
        .collect();
    let split_of = |s: &Selected| {
        if is_holdout(&s.vehicle) {
            Split::Holdout
        } else if unit_hash(&s.episode) < config.val_fraction && !kept_in_train.contains(&s.episode)
        {
            Split::Val
        } else {
            Split::Train
        }
    };
    let names = config.layout.names();
    let bounds = match &config.bounds_file {
        Some(path) => {
            let b: Bounds = serde_json::from_str(&fs_err::read_to_string(path)?)
                .with_context(|| format!("{}: not a bounds file", path.display()))?;
            if b.dimension_names != names {
                bail!(
                    "{}: its dimension names do not match the physics layout ({} dimensions)",
                    path.display(),
                    names.len()
                );
            }
            b
        }
        None => {
            let train: Vec<(&[f64], &[u32])> = vehicles
                .iter()
                .filter(|(id, _)| !is_holdout(id))
                .map(|(_, p)| (p.raw.as_slice(), p.mask.as_slice()))
                .collect();
            Bounds::from_vectors(names.clone(), &train)
        }
    };

    // 4. Samples, split by split, in batches of episodes read in parallel (bounded memory).
    let tmp = partial_dir(&config.out)?;
    let result = write_dataset(
        config,
        &tmp,
        &usable,
        &split_of,
        &vehicles,
        &bounds,
        &mut skipped,
    );
    let written = match result {
        Ok(r) => r,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    let stats = DatasetStats {
        splits: written.stats,
        skipped: skipped.clone(),
    };
    write_json(&tmp.join("index.json"), &written.index)?;
    write_json(&tmp.join("stats.json"), &stats)?;
    fs_err::rename(&tmp, &config.out)?;
    let samples = written
        .index
        .splits
        .iter()
        .map(|(k, s)| (k.clone(), s.samples))
        .collect();
    let episodes = written
        .index
        .splits
        .iter()
        .map(|(k, s)| (k.clone(), s.episodes))
        .collect();
    Ok(PrepReport {
        out: config.out.clone(),
        samples,
        episodes,
        skipped,
        input_bytes: written.input_bytes,
    })
}

/// What the samples were written as.
struct Written {
    index: DatasetIndex,
    stats: BTreeMap<String, SplitStats>,
    input_bytes: u64,
}

fn write_dataset(
    config: &PrepConfig,
    root: &Path,
    episodes: &[(Selected, String)],
    split_of: &dyn Fn(&Selected) -> Split,
    vehicles: &BTreeMap<String, VehiclePhysics>,
    bounds: &Bounds,
    skipped: &mut Vec<Skipped>,
) -> Result<Written> {
    // One thread: everything on this one. More: episodes are read and compressed on the pool,
    // a few ahead, while this thread writes them in order.
    let pool = if config.jobs > 1 {
        Some(pool(config.jobs)?)
    } else {
        None
    };
    let max_bytes = (config.shard_size_mb * 1024.0 * 1024.0) as u64;
    let mut index_splits = BTreeMap::new();
    let mut stats_splits = BTreeMap::new();
    let mut input_bytes = 0u64;
    for split in Split::ALL {
        let of_split: Vec<&(Selected, String)> = episodes
            .iter()
            .filter(|(e, _)| split_of(e) == split)
            .collect();
        let mut writer = ShardWriter::new(root, split.as_str(), max_bytes)?;
        let mut per_vehicle: BTreeMap<String, EpisodeStats> = BTreeMap::new();
        let mut frames_left: BTreeMap<&str, usize> = BTreeMap::new();
        let mut used_episodes = 0;
        for_each_in_order(
            pool.as_ref(),
            2 * config.jobs,
            &of_split,
            |(selected, id)| episode_samples(config, selected, &vehicles[id], bounds),
            |i, result| -> Result<()> {
                let selected = &of_split[i].0;
                let EpisodeSamples {
                    frames,
                    stats,
                    input_bytes: bytes,
                } = match result {
                    Ok(r) => r,
                    Err(error) if config.strict => return Err(error.into()),
                    Err(error) => {
                        skipped.push(Skipped {
                            path: selected.path.display().to_string(),
                            error: mvdata_schemas::error_chain(&error),
                        });
                        return Ok(());
                    }
                };
                input_bytes += bytes;
                let left = frames_left
                    .entry(&selected.vehicle)
                    .or_insert(config.max_frames.unwrap_or(usize::MAX));
                let take = frames.len().min(*left);
                *left -= take;
                for frame in &frames[..take] {
                    writer.push(frame)?;
                }
                if take > 0 {
                    used_episodes += 1;
                }
                let mut kept = stats.clone();
                if take < frames.len() {
                    // Statistics follow the samples actually kept only approximately when
                    // --max-frames cuts an episode: scale the sums.
                    let share = take as f64 / frames.len().max(1) as f64;
                    kept.samples = take as u64;
                    kept.last_wp_sum = [stats.last_wp_sum[0] * share, stats.last_wp_sum[1] * share];
                    kept.speed_sum = stats.speed_sum * share;
                    kept.standing = (stats.standing as f64 * share).round() as u64;
                }
                per_vehicle
                    .entry(selected.vehicle.clone())
                    .or_default()
                    .merge(&kept);
                Ok(())
            },
        )?;
        let shards: Vec<ShardInfo> = writer.finish()?;
        let total: u64 = shards.iter().map(|s| s.samples).sum();
        let mut all = EpisodeStats::default();
        for s in per_vehicle.values() {
            all.merge(s);
        }
        index_splits.insert(
            split.as_str().to_owned(),
            SplitIndex {
                samples: total,
                episodes: used_episodes,
                vehicles: per_vehicle.keys().cloned().collect(),
                shards,
            },
        );
        stats_splits.insert(
            split.as_str().to_owned(),
            SplitStats {
                all: all.summary(),
                physics_values_outside_0_1: all.physics_outside,
                per_vehicle: per_vehicle
                    .iter()
                    .map(|(v, s)| (v.clone(), s.summary()))
                    .collect(),
            },
        );
    }
    let index = DatasetIndex {
        format: FORMAT.into(),
        format_version: FORMAT_VERSION,
        software: format!("mvprep {}", env!("CARGO_PKG_VERSION")),
        splits: index_splits,
        labels: LabelsIndex {
            pred_len: config.labels.pred_len,
            wp_interval_s: config.labels.wp_interval_s,
            skip_first_s: config.labels.skip_first_s,
        },
        balance: BalanceIndex {
            standing_below_mps: f64::from(STANDING_BELOW_MPS),
            max_standing_share: config.max_standing_share,
        },
        physics: PhysicsIndex {
            dimension_names: bounds.dimension_names.clone(),
            torque_points: config.layout.torque_points,
            gears: config.layout.gears,
            extended: config.layout.extended,
            normalization: "min-max over the train vehicles; padded entries 0 with mask 0".into(),
            bounds: MinMax {
                min: bounds.min.clone(),
                max: bounds.max.clone(),
            },
        },
        sample_fields: crate::sample::FIELDS
            .iter()
            .map(|f| f.to_string())
            .collect(),
        val_fraction: config.val_fraction,
    };
    Ok(Written {
        index,
        stats: stats_splits,
        input_bytes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn share_of_standing(standing: &[bool], keep: &[bool]) -> f64 {
        let kept = keep.iter().filter(|k| **k).count();
        let kept_standing = standing
            .iter()
            .zip(keep)
            .filter(|(s, k)| **s && **k)
            .count();
        kept_standing as f64 / kept as f64
    }

    #[test]
    fn standing_samples_are_thinned_evenly_to_the_share() {
        // 30 moving, then 60 standing at a light, then 10 moving: 60 % standing.
        let standing: Vec<bool> = (0..100).map(|i| (30..90).contains(&i)).collect();
        let keep = thin_standing(&standing, 0.25);
        // Every moving sample stays; 40 moving allow 40 / 3 = 13 standing ones.
        assert!(standing.iter().zip(&keep).all(|(s, k)| *s || *k));
        assert_eq!(keep.iter().filter(|k| **k).count(), 40 + 13);
        assert!(share_of_standing(&standing, &keep) <= 0.25);
        // Spread over the wait, not its first 13 samples.
        let kept_at: Vec<usize> = (0..100).filter(|&i| standing[i] && keep[i]).collect();
        assert!(
            kept_at[0] < 36 && *kept_at.last().unwrap() > 84,
            "{kept_at:?}"
        );
        // A share the episode already meets keeps everything; 0 drops every standing sample.
        assert!(thin_standing(&standing, 0.6).iter().all(|k| *k));
        assert!(thin_standing(&standing, 1.0).iter().all(|k| *k));
        assert_eq!(
            thin_standing(&standing, 0.0).iter().filter(|k| **k).count(),
            40
        );
        // An episode that never moves keeps nothing below a share of 1.
        assert!(thin_standing(&[true; 5], 0.5).iter().all(|k| !*k));
    }
}
