//! A dataset's `index.json` (what it holds and how it was made) and `stats.json` (label and
//! speed statistics per split and vehicle), as types (docs/shards.md lists every field).
//! Both are written through a `serde_json::Value`, so their keys are sorted as in every JSON
//! file mvprep writes.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::batch::Skipped;
use crate::shard::ShardInfo;

/// The shard format version in index.json.
pub const FORMAT_VERSION: u32 = 1;
/// The `format` of index.json.
pub const FORMAT: &str = "mvdata-shards";

/// A dataset's splits, in the order they are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Split {
    Train,
    Val,
    Holdout,
}

impl Split {
    pub const ALL: [Split; 3] = [Split::Train, Split::Val, Split::Holdout];

    /// The split's name in index.json, stats.json and shard file names.
    pub fn as_str(self) -> &'static str {
        match self {
            Split::Train => "train",
            Split::Val => "val",
            Split::Holdout => "holdout",
        }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// `index.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetIndex {
    pub format: String,
    pub format_version: u32,
    pub software: String,
    /// By split name (`train`, `val`, `holdout`).
    pub splits: BTreeMap<String, SplitIndex>,
    pub labels: LabelsIndex,
    pub balance: BalanceIndex,
    pub physics: PhysicsIndex,
    pub sample_fields: Vec<String>,
    pub val_fraction: f64,
}

/// One split's shards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitIndex {
    pub samples: u64,
    pub episodes: usize,
    pub vehicles: Vec<String>,
    pub shards: Vec<ShardInfo>,
}

/// How the waypoint labels were made.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabelsIndex {
    pub pred_len: usize,
    pub wp_interval_s: f64,
    pub skip_first_s: f64,
}

/// How standing samples were thinned.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BalanceIndex {
    pub standing_below_mps: f64,
    pub max_standing_share: Option<f64>,
}

/// The physics vector's layout and normalisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicsIndex {
    pub dimension_names: Vec<String>,
    pub torque_points: usize,
    pub gears: usize,
    pub extended: bool,
    pub normalization: String,
    pub bounds: MinMax,
}

/// Per-dimension normalisation bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MinMax {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
}

/// `stats.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetStats {
    pub splits: BTreeMap<String, SplitStats>,
    pub skipped: Vec<Skipped>,
}

/// One split's statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitStats {
    pub all: SampleStats,
    pub physics_values_outside_0_1: usize,
    pub per_vehicle: BTreeMap<String, SampleStats>,
}

/// Statistics of a set of samples: the final waypoint and the speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleStats {
    pub samples: u64,
    pub final_waypoint_mean_m: [f64; 2],
    /// None without samples.
    pub final_waypoint_min_m: Option<[f64; 2]>,
    pub final_waypoint_max_m: Option<[f64; 2]>,
    pub speed_mean_mps: f64,
    pub speed_max_mps: f64,
    pub standing_share: f64,
}

/// Writes `value` as pretty JSON with sorted keys.
pub fn write_json(path: &Path, value: &impl Serialize) -> std::io::Result<()> {
    let sorted = serde_json::to_value(value)?;
    fs_err::write(path, serde_json::to_vec_pretty(&sorted)?)
}
