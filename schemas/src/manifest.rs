//! `manifest.jsonl` of a collection: one JSON object per episode, written by `mvcollect` and
//! read by `mvprep` and `mvcollect merge` (docs/data-format.md).

use serde::{Deserialize, Serialize};

/// The manifest's file name inside a collection directory.
pub const MANIFEST: &str = "manifest.jsonl";

/// How an episode ended, as the manifest and the episode summary record it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EpisodeStatus {
    /// Recorded, and the expert committed no infraction.
    Clean,
    /// Recorded, with at least one infraction.
    Infraction,
    /// Not recorded (the episode failed on every attempt, or has not run yet).
    Failed,
}

impl EpisodeStatus {
    pub const ALL: [EpisodeStatus; 3] = [
        EpisodeStatus::Clean,
        EpisodeStatus::Infraction,
        EpisodeStatus::Failed,
    ];

    /// The name written to the manifest and the summary.
    pub fn as_str(self) -> &'static str {
        match self {
            EpisodeStatus::Clean => "clean",
            EpisodeStatus::Infraction => "infraction",
            EpisodeStatus::Failed => "failed",
        }
    }

    /// Whether the episode's file exists (it was recorded).
    pub fn is_recorded(self) -> bool {
        self != EpisodeStatus::Failed
    }
}

impl std::fmt::Display for EpisodeStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One episode's line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    pub episode: String,
    /// Relative to the collection directory (or to the merged one's parts).
    pub path: String,
    pub vehicle: String,
    pub town: String,
    pub route_index: usize,
    pub seed: u64,
    pub status: EpisodeStatus,
    pub frames: u64,
    pub route_completion: f64,
    pub infraction_penalty: f64,
    pub driving_score: f64,
    pub sha256: String,
    pub bytes: u64,
    pub attempts: u32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statuses_are_written_by_name() {
        for status in EpisodeStatus::ALL {
            let json = serde_json::to_string(&status).unwrap();
            assert_eq!(json, format!("\"{}\"", status.as_str()));
            assert_eq!(
                serde_json::from_str::<EpisodeStatus>(&json).unwrap(),
                status
            );
        }
        assert!(serde_json::from_str::<EpisodeStatus>("\"crashed\"").is_err());
    }
}
