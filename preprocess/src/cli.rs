//! `mvprep`'s command line: the commands and their options. Defaults come from the types
//! they configure (the label settings, the physics layout).

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::labels::LabelConfig;
use mvdata_schemas::layout_args::LayoutArgs;

/// Turns mvcollect episodes into training shards any trainer can read (docs/shards.md).
#[derive(Debug, Parser)]
#[command(name = "mvprep", version)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build shards from one or more mvcollect output directories.
    Shards(ShardsArgs),
    /// Export episodes in another trainer's on-disk layout (docs/transfuser-export.md).
    Export(ExportArgs),
    /// Show an episode (EPISODE.mcap) or samples of a dataset (a directory with index.json) in
    /// Rerun: write an .rrd file or open a viewer (docs/inspection.md).
    Rerun(RerunArgs),
}

/// Layouts `mvprep export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ExportFormat {
    /// TransFuser++ / carla_garage: route folders of rgb, semantics, depth, lidar (LAZ),
    /// measurements and boxes per frame, one folder per vehicle.
    Transfuser,
}

#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// The layout to write.
    #[arg(long, value_enum, default_value_t = ExportFormat::Transfuser)]
    pub format: ExportFormat,
}

/// What `mvprep shards` and `mvprep export` share: inputs, output, the episode selection, and
/// how to run.
#[derive(Debug, Args)]
pub struct CommonArgs {
    /// mvcollect output directories (each with a manifest.jsonl).
    #[arg(required = true)]
    pub inputs: Vec<PathBuf>,
    /// The directory to create (must not exist).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Also use episodes with infractions (default: clean episodes only).
    #[arg(long)]
    pub include_infractions: bool,
    /// Only these vehicles (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    pub vehicles: Option<Vec<String>>,
    /// Leave out these vehicles (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    pub exclude: Option<Vec<String>>,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Fail on the first unusable episode instead of skipping it.
    #[arg(long)]
    pub strict: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    pub json: bool,
}

impl CommonArgs {
    pub fn filter(&self) -> crate::select::Filter {
        crate::select::Filter {
            include_infractions: self.include_infractions,
            vehicles: self.vehicles.clone(),
            exclude: self.exclude.clone().unwrap_or_default(),
        }
    }

    pub fn jobs(&self) -> usize {
        self.jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

#[derive(Debug, Args)]
pub struct RerunArgs {
    /// An episode file or a dataset directory written by `mvprep shards`.
    pub input: PathBuf,
    /// The .rrd file to write (default: the input's name with .rrd, in the current directory).
    #[arg(short, long, conflicts_with = "spawn")]
    pub out: Option<PathBuf>,
    /// Open a Rerun viewer (`rerun` on the PATH) instead of writing a file.
    #[arg(long)]
    pub spawn: bool,
    /// Dataset: the split to show.
    #[arg(long, default_value = "train")]
    pub split: String,
    /// Dataset: the sample to show, or a range `A..B` (B excluded), numbered across the split's
    /// shards.
    #[arg(long, default_value = "0")]
    pub sample: String,
}

#[derive(Debug, Args)]
pub struct ShardsArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// At most this many samples per vehicle (few-shot subsets).
    #[arg(long)]
    pub max_frames: Option<usize>,
    /// Drop standing samples (speed below 0.1 m/s), evenly spread over each episode, until
    /// they are at most this share of the episode's samples (0-1; default: keep all).
    #[arg(long, value_parser = share_in_0_1)]
    pub max_standing_share: Option<f64>,
    /// Share of the train vehicles' episodes held back as the val split.
    #[arg(long, default_value_t = 0.1)]
    pub val_fraction: f64,
    /// The holdout vehicles (comma-separated; default: those whose role is holdout).
    #[arg(long, value_delimiter = ',')]
    pub holdout: Option<Vec<String>>,
    /// Future waypoints per sample.
    #[arg(long, default_value_t = LabelConfig::default().pred_len)]
    pub pred_len: usize,
    /// Time between waypoints, s.
    #[arg(long, default_value_t = LabelConfig::default().wp_interval_s)]
    pub wp_interval_s: f64,
    /// Skip the first seconds of every episode.
    #[arg(long, default_value_t = LabelConfig::default().skip_first_s)]
    pub skip_first_s: f64,
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Normalisation bounds from a file (the `physics.bounds` of another dataset's index.json,
    /// as {"dimension_names", "min", "max"}) instead of computing them over the train vehicles.
    #[arg(long)]
    pub bounds: Option<PathBuf>,
    /// Target shard size, MiB.
    #[arg(long, default_value_t = 256.0)]
    pub shard_size_mb: f64,
    /// Include the depth image in every sample.
    #[arg(long)]
    pub depth: bool,
    /// Include the semantic image in every sample.
    #[arg(long)]
    pub semantics: bool,
}

fn share_in_0_1(s: &str) -> anyhow::Result<f64> {
    let v: f64 = s.parse().map_err(|e| anyhow::anyhow!("{s:?}: {e}"))?;
    anyhow::ensure!(
        (0.0..=1.0).contains(&v),
        "{v} is not a share between 0 and 1"
    );
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_shards_options() {
        let cli = Cli::try_parse_from([
            "mvprep",
            "shards",
            "a",
            "b",
            "-o",
            "out",
            "--exclude",
            "x,y",
            "--holdout",
            "z",
            "--max-frames",
            "10",
        ])
        .unwrap();
        let Command::Shards(a) = cli.command else {
            panic!("parsed as shards")
        };
        assert_eq!(a.common.inputs, [PathBuf::from("a"), PathBuf::from("b")]);
        assert_eq!(a.common.exclude, Some(vec!["x".to_owned(), "y".to_owned()]));
        assert_eq!(a.holdout, Some(vec!["z".to_owned()]));
        assert_eq!(a.max_frames, Some(10));
        assert_eq!(
            (a.pred_len, a.layout.torque_points, a.layout.gears),
            (8, 4, 9)
        );
        // The defaults are the label and layout types' own.
        let layout = mvdata_schemas::PhysicsLayout::default();
        assert_eq!(
            (a.pred_len, a.layout.torque_points, a.layout.gears),
            (
                LabelConfig::default().pred_len,
                layout.torque_points,
                layout.gears
            )
        );
        assert!(
            Cli::try_parse_from(["mvprep", "shards", "-o", "out"]).is_err(),
            "inputs are required"
        );
    }

    #[test]
    fn parses_rerun_options() {
        let cli = Cli::try_parse_from(["mvprep", "rerun", "ep.mcap", "--spawn"]).unwrap();
        let Command::Rerun(a) = cli.command else {
            panic!("parsed as rerun")
        };
        assert!(a.spawn && a.out.is_none());
        assert!(
            Cli::try_parse_from(["mvprep", "rerun", "ep.mcap", "--spawn", "-o", "x.rrd"]).is_err(),
            "--spawn and -o exclude each other"
        );
    }
}
