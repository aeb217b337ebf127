//! `mvprep`: training shards from recorded episodes. Errors are reported once, here.
//! Exit codes: 0 success, 1 error, 2 usage error, 3 finished but some episodes were skipped.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Args, Parser, Subcommand};

use mvdata_preprocess::episode::Wanted;
use mvdata_preprocess::labels::LabelConfig;
use mvdata_preprocess::prep::{self, PrepConfig};
use mvdata_schemas::PhysicsLayout;

/// Turns mvcollect episodes into training shards any trainer can read (docs/shards.md).
#[derive(Debug, Parser)]
#[command(name = "mvprep", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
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
enum ExportFormat {
    /// TransFuser++ / carla_garage: route folders of rgb, semantics, depth, lidar (LAZ),
    /// measurements and boxes per frame, one folder per vehicle.
    Transfuser,
}

#[derive(Debug, Args)]
struct ExportArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// The layout to write.
    #[arg(long, value_enum, default_value_t = ExportFormat::Transfuser)]
    format: ExportFormat,
}

/// What `mvprep shards` and `mvprep export` share: inputs, output, the episode selection, and
/// how to run.
#[derive(Debug, Args)]
struct CommonArgs {
    /// mvcollect output directories (each with a manifest.jsonl).
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// The directory to create (must not exist).
    #[arg(short, long)]
    out: PathBuf,
    /// Also use episodes with infractions (default: clean episodes only).
    #[arg(long)]
    include_infractions: bool,
    /// Only these vehicles (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    vehicles: Option<Vec<String>>,
    /// Leave out these vehicles (comma-separated ids).
    #[arg(long, value_delimiter = ',')]
    exclude: Option<Vec<String>>,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Fail on the first unusable episode instead of skipping it.
    #[arg(long)]
    strict: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
}

impl CommonArgs {
    fn filter(&self) -> mvdata_preprocess::select::Filter {
        mvdata_preprocess::select::Filter {
            include_infractions: self.include_infractions,
            vehicles: self.vehicles.clone(),
            exclude: self.exclude.clone().unwrap_or_default(),
        }
    }

    fn jobs(&self) -> usize {
        self.jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    }
}

fn export(a: ExportArgs) -> Result<ExitCode> {
    use mvdata_preprocess::transfuser::{self, ExportConfig};
    let ExportFormat::Transfuser = a.format;
    let c = a.common;
    let report = transfuser::run(&ExportConfig {
        filter: c.filter(),
        jobs: c.jobs(),
        inputs: c.inputs,
        out: c.out,
        strict: c.strict,
    })?;
    let frames: usize = report.routes.iter().map(|r| r.frames).sum();
    let counts = format!("{} route folder(s), {frames} frames", report.routes.len());
    finish(c.json, &report, &report.out, &report.skipped, &counts)
}

/// Prints what a command wrote (`--json`: the whole report on stdout; otherwise its output
/// directory) and the skipped episodes; exit code 3 when any was skipped.
fn finish(
    json: bool,
    report: &impl serde::Serialize,
    out: &std::path::Path,
    skipped: &[prep::Skipped],
    counts: &str,
) -> Result<ExitCode> {
    if json {
        println!("{}", serde_json::to_string_pretty(report)?);
    } else {
        println!("{}", out.display());
    }
    for s in skipped {
        eprintln!("skipped: {}", s.error);
    }
    eprintln!("{counts}; {} episode(s) skipped", skipped.len());
    Ok(if skipped.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(3)
    })
}

#[derive(Debug, Args)]
struct RerunArgs {
    /// An episode file or a dataset directory written by `mvprep shards`.
    input: PathBuf,
    /// The .rrd file to write (default: the input's name with .rrd, in the current directory).
    #[arg(short, long, conflicts_with = "spawn")]
    out: Option<PathBuf>,
    /// Open a Rerun viewer (`rerun` on the PATH) instead of writing a file.
    #[arg(long)]
    spawn: bool,
    /// Dataset: the split to show.
    #[arg(long, default_value = "train")]
    split: String,
    /// Dataset: the sample to show, or a range `A..B` (B excluded), numbered across the split's
    /// shards.
    #[arg(long, default_value = "0")]
    sample: String,
}

#[derive(Debug, Args)]
struct ShardsArgs {
    #[command(flatten)]
    common: CommonArgs,
    /// At most this many samples per vehicle (few-shot subsets).
    #[arg(long)]
    max_frames: Option<usize>,
    /// Drop standing samples (speed below 0.1 m/s), evenly spread over each episode, until
    /// they are at most this share of the episode's samples (0-1; default: keep all).
    #[arg(long, value_parser = share_in_0_1)]
    max_standing_share: Option<f64>,
    /// Share of the train vehicles' episodes held back as the val split.
    #[arg(long, default_value_t = 0.1)]
    val_fraction: f64,
    /// The holdout vehicles (comma-separated; default: those whose role is holdout).
    #[arg(long, value_delimiter = ',')]
    holdout: Option<Vec<String>>,
    /// Future waypoints per sample.
    #[arg(long, default_value_t = 8)]
    pred_len: usize,
    /// Time between waypoints, s.
    #[arg(long, default_value_t = 0.25)]
    wp_interval_s: f64,
    /// Skip the first seconds of every episode.
    #[arg(long, default_value_t = 2.5)]
    skip_first_s: f64,
    /// Torque-curve points in the physics vector.
    #[arg(long, default_value_t = 4)]
    torque_points: usize,
    /// Gears in the physics vector.
    #[arg(long, default_value_t = 9)]
    gears: usize,
    /// Append the properties beyond the paper's vector that change motion (final ratio, drag,
    /// brake torques, steer setting, gear switch time, track width, tyre friction).
    #[arg(long)]
    extended_physics: bool,
    /// Normalisation bounds from a file (the `physics.bounds` of another dataset's index.json,
    /// as {"dimension_names", "min", "max"}) instead of computing them over the train vehicles.
    #[arg(long)]
    bounds: Option<PathBuf>,
    /// Target shard size, MiB.
    #[arg(long, default_value_t = 256.0)]
    shard_size_mb: f64,
    /// Include the depth image in every sample.
    #[arg(long)]
    depth: bool,
    /// Include the semantic image in every sample.
    #[arg(long)]
    semantics: bool,
}

fn share_in_0_1(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|e| format!("{s:?}: {e}"))?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is not a share between 0 and 1"))
    }
}

fn shards(a: ShardsArgs) -> Result<ExitCode> {
    let c = a.common;
    let config = PrepConfig {
        filter: c.filter(),
        jobs: c.jobs(),
        inputs: c.inputs,
        out: c.out,
        max_frames: a.max_frames,
        max_standing_share: a.max_standing_share,
        val_fraction: a.val_fraction,
        holdout: a.holdout,
        labels: LabelConfig {
            pred_len: a.pred_len,
            wp_interval_s: a.wp_interval_s,
            skip_first_s: a.skip_first_s,
        },
        layout: PhysicsLayout {
            torque_points: a.torque_points,
            gears: a.gears,
            extended: a.extended_physics,
        },
        bounds_file: a.bounds,
        shard_size_mb: a.shard_size_mb,
        strict: c.strict,
        wanted: Wanted {
            depth: a.depth,
            semantic: a.semantics,
        },
    };
    let report = prep::run(&config)?;
    let counts = format!(
        "samples: train {}, val {}, holdout {}",
        report.samples.get("train").unwrap_or(&0),
        report.samples.get("val").unwrap_or(&0),
        report.samples.get("holdout").unwrap_or(&0),
    );
    finish(c.json, &report, &report.out, &report.skipped, &counts)
}

/// `A` or `A..B` as (first, count).
fn parse_sample_range(text: &str) -> Result<(usize, usize)> {
    let bad = || anyhow::anyhow!("--sample {text:?}: expected K or A..B with A < B");
    match text.split_once("..") {
        None => Ok((text.parse().map_err(|_| bad())?, 1)),
        Some((a, b)) => {
            let (a, b): (usize, usize) =
                (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
            if a < b { Ok((a, b - a)) } else { Err(bad()) }
        }
    }
}

#[cfg(feature = "rerun")]
fn rerun(a: RerunArgs) -> Result<ExitCode> {
    use mvdata_preprocess::inspect::{self, SampleRange, Sink};
    let is_dataset = a.input.is_dir();
    let sink = if a.spawn {
        Sink::Spawn
    } else {
        let default = || {
            let stem = a
                .input
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if is_dataset {
                PathBuf::from(format!(
                    "{stem}-{}-{}.rrd",
                    a.split,
                    a.sample.replace("..", "-")
                ))
            } else {
                PathBuf::from(format!("{stem}.rrd"))
            }
        };
        Sink::File(a.out.clone().unwrap_or_else(default))
    };
    if is_dataset {
        let (first, count) = parse_sample_range(&a.sample)?;
        let range = SampleRange {
            split: a.split.clone(),
            first,
            count,
        };
        let n = inspect::log_samples(&a.input, &range, &sink)?;
        eprintln!("{n} sample(s) of {} / {}", a.input.display(), a.split);
    } else {
        let r = inspect::log_episode(&a.input, &sink)?;
        eprintln!(
            "{}: {} steps, {} frames, {} infraction(s)",
            a.input.display(),
            r.steps,
            r.frames,
            r.infractions
        );
    }
    if let Sink::File(path) = &sink {
        println!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(not(feature = "rerun"))]
fn rerun(a: RerunArgs) -> Result<ExitCode> {
    parse_sample_range(&a.sample)?;
    anyhow::bail!(
        "this mvprep was built without Rerun support: build it with `cargo build --release -p mvdata-preprocess --features rerun` (scripts/run.sh does)"
    )
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Shards(args) => shards(args),
        Command::Export(args) => export(args),
        Command::Rerun(args) => rerun(args),
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        ExitCode::from(1)
    })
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
        assert_eq!((a.pred_len, a.torque_points, a.gears), (8, 4, 9));
        assert!(
            Cli::try_parse_from(["mvprep", "shards", "-o", "out"]).is_err(),
            "inputs are required"
        );
    }

    #[test]
    fn parses_sample_ranges() {
        assert_eq!(parse_sample_range("7").unwrap(), (7, 1));
        assert_eq!(parse_sample_range("3..10").unwrap(), (3, 7));
        for bad in ["", "x", "5..5", "6..2", "1..", "-1"] {
            assert!(parse_sample_range(bad).is_err(), "{bad:?}");
        }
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
