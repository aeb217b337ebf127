//! Writing and reading `OUT/manifest.jsonl` (its line is `mvdata_schemas::ManifestEntry`).
//! Lines are appended as episodes finish (so a crash loses nothing), and the file is rewritten
//! in plan order at the end.

use std::io::{BufRead, Write};
use std::path::Path;

use mvdata_schemas::EpisodeStatus;
pub use mvdata_schemas::manifest::{MANIFEST, ManifestEntry};

use super::plan::EpisodeJob;

/// A job's line before it has run (or after it failed `attempts` times).
pub fn failed(job: &EpisodeJob, attempts: u32) -> ManifestEntry {
    ManifestEntry {
        episode: job.episode.clone(),
        path: job.relative_path().to_string_lossy().into_owned(),
        vehicle: job.profile.id.clone(),
        town: job.town.name(),
        route_index: job.route_index,
        seed: job.seed,
        status: EpisodeStatus::Failed,
        frames: 0,
        route_completion: 0.0,
        infraction_penalty: 0.0,
        driving_score: 0.0,
        sha256: String::new(),
        bytes: 0,
        attempts,
        error: None,
    }
}

/// Reads a manifest, skipping lines that do not parse (a line cut by a crash); the later line
/// of an episode wins.
pub fn read(path: &Path) -> std::io::Result<Vec<ManifestEntry>> {
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e),
    };
    let mut out: Vec<ManifestEntry> = Vec::new();
    for line in std::io::BufReader::new(file).lines() {
        let line = line?;
        if let Ok(entry) = serde_json::from_str::<ManifestEntry>(&line) {
            out.retain(|e| e.episode != entry.episode);
            out.push(entry);
        }
    }
    Ok(out)
}

/// Appends one line and flushes it to disk.
pub fn append(path: &Path, entry: &ManifestEntry) -> std::io::Result<()> {
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)?;
    let mut line = serde_json::to_string(entry).map_err(std::io::Error::other)?;
    line.push('\n');
    file.write_all(line.as_bytes())?;
    file.sync_data()
}

/// Rewrites the whole manifest atomically.
pub fn rewrite(path: &Path, entries: &[ManifestEntry]) -> std::io::Result<()> {
    let mut text = String::new();
    for e in entries {
        text.push_str(&serde_json::to_string(e).map_err(std::io::Error::other)?);
        text.push('\n');
    }
    mvdata_publish::write_atomic(path, text.as_bytes())
}
