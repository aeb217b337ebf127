//! `run.json`: which plan an output directory belongs to (the SHA-256 of its jobs) and which
//! shard of it the directory holds, with the shard's episodes in plan order. A `--resume`
//! never mixes two plans or two shards in one directory, and `mvcollect merge` checks that
//! parts belong to one plan and cover it.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::plan::{EpisodeJob, Shard};

pub const RUN_FILE: &str = "run.json";
const FORMAT: &str = "mvdata-run";
const FORMAT_VERSION: u32 = 1;

/// The contents of `run.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunRecord {
    pub format: String,
    pub format_version: u32,
    /// SHA-256 (hex) of the whole plan: every job's JSON line, in plan order.
    pub plan_sha256: String,
    /// Jobs in the whole plan.
    pub plan_jobs: usize,
    /// This directory holds the jobs whose plan line modulo `shard_count` is `shard_index`.
    pub shard_index: usize,
    pub shard_count: usize,
    /// The episodes of this shard, in plan order.
    pub episodes: Vec<String>,
}

/// Why a `run.json` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RunRecordError {
    #[error("{path}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not an mvdata run record ({reason})")]
    Invalid { path: String, reason: String },
}

/// SHA-256 (hex) of a plan: each job as its JSON line (what `mvcollect plan` writes).
pub fn plan_sha256(jobs: &[EpisodeJob]) -> String {
    let mut hasher = Sha256::new();
    for job in jobs {
        hasher.update(
            serde_json::to_string(job)
                .expect("a job serialises")
                .as_bytes(),
        );
        hasher.update(b"\n");
    }
    hex(&hasher.finalize())
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

impl RunRecord {
    /// The record of shard `shard` (the whole plan if `None`) of `plan`.
    pub fn new(plan: &[EpisodeJob], shard: Option<Shard>) -> RunRecord {
        let shard = shard.unwrap_or(Shard { index: 0, count: 1 });
        RunRecord {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            plan_sha256: plan_sha256(plan),
            plan_jobs: plan.len(),
            shard_index: shard.index,
            shard_count: shard.count,
            episodes: shard.select(plan).into_iter().map(|j| j.episode).collect(),
        }
    }

    /// The record of a directory, or `None` if it has none.
    pub fn read(dir: &Path) -> Result<Option<RunRecord>, RunRecordError> {
        let path = dir.join(RUN_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(source) => {
                return Err(RunRecordError::Io {
                    path: path.display().to_string(),
                    source,
                });
            }
        };
        let invalid = |reason: String| RunRecordError::Invalid {
            path: path.display().to_string(),
            reason,
        };
        let record: RunRecord = serde_json::from_str(&text).map_err(|e| invalid(e.to_string()))?;
        if record.format != FORMAT || record.format_version != FORMAT_VERSION {
            return Err(invalid(format!(
                "format {} version {}, expected {FORMAT} version {FORMAT_VERSION}",
                record.format, record.format_version
            )));
        }
        if record.shard_count == 0 || record.shard_index >= record.shard_count {
            return Err(invalid(format!(
                "shard {}/{}",
                record.shard_index, record.shard_count
            )));
        }
        Ok(Some(record))
    }

    /// Writes `dir/run.json` atomically.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let mut text = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        text.push('\n');
        mvdata_publish::write_atomic(&dir.join(RUN_FILE), text.as_bytes())
    }

    /// `shard I/N of plan <sha, 12 digits> (<jobs> jobs)`, for messages.
    pub fn describe(&self) -> String {
        format!(
            "shard {}/{} of plan {} ({} jobs)",
            self.shard_index,
            self.shard_count,
            &self.plan_sha256[..12.min(self.plan_sha256.len())],
            self.plan_jobs
        )
    }

    /// The plan line of this shard's k-th episode.
    pub fn plan_line(&self, k: usize) -> usize {
        self.shard_index + k * self.shard_count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_run_record_is_refused_with_its_path_and_reason() {
        let dir = tempfile::tempdir().unwrap();
        assert!(RunRecord::read(dir.path()).unwrap().is_none());
        let write = |text: &str| std::fs::write(dir.path().join(RUN_FILE), text).unwrap();
        write("{not json");
        let err = RunRecord::read(dir.path()).unwrap_err().to_string();
        assert!(err.contains("run.json: not an mvdata run record"), "{err}");
        let record = RunRecord {
            format: FORMAT.into(),
            format_version: FORMAT_VERSION,
            plan_sha256: "ab".repeat(32),
            plan_jobs: 4,
            shard_index: 1,
            shard_count: 2,
            episodes: vec!["e1".into(), "e3".into()],
        };
        record.write(dir.path()).unwrap();
        assert_eq!(RunRecord::read(dir.path()).unwrap(), Some(record.clone()));
        assert_eq!(record.plan_line(1), 3);
        assert_eq!(
            record.describe(),
            format!("shard 1/2 of plan {} (4 jobs)", "ab".repeat(6))
        );
        write(
            &serde_json::to_string(&RunRecord {
                shard_index: 2,
                ..record.clone()
            })
            .unwrap(),
        );
        let err = RunRecord::read(dir.path()).unwrap_err().to_string();
        assert!(err.contains("shard 2/2"), "{err}");
        write(
            &serde_json::to_string(&RunRecord {
                format_version: 9,
                ..record
            })
            .unwrap(),
        );
        let err = RunRecord::read(dir.path()).unwrap_err().to_string();
        assert!(
            err.contains("version 9, expected mvdata-run version 1"),
            "{err}"
        );
    }
}
