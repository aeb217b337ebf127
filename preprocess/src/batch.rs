//! What the commands over many episodes (`shards`, `export`) share: their worker pool and the
//! record of an episode they skipped.

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

/// An episode that could not be used, and why (the text names the file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Skipped {
    pub path: String,
    pub error: String,
}

/// A pool of `jobs` worker threads (at least one), named `mvprep-N`.
pub fn pool(jobs: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .thread_name(|i| format!("mvprep-{i}"))
        .build()
        .context("starting the worker threads")
}
