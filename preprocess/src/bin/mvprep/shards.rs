//! `mvprep shards`: training shards from recorded episodes.

use std::process::ExitCode;

use anyhow::Result;

use mvdata_preprocess::episode::Wanted;
use mvdata_preprocess::index::Split;
use mvdata_preprocess::labels::LabelConfig;
use mvdata_preprocess::prep::{self, PrepConfig};

use crate::report::finish;
use mvdata_preprocess::cli::ShardsArgs;

pub fn run(a: ShardsArgs) -> Result<ExitCode> {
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
        layout: a.layout.into(),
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
        report.samples.get(Split::Train.as_str()).unwrap_or(&0),
        report.samples.get(Split::Val.as_str()).unwrap_or(&0),
        report.samples.get(Split::Holdout.as_str()).unwrap_or(&0),
    );
    finish(c.json, &report, &report.out, &report.skipped, &counts)
}
