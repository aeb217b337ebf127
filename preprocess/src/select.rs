//! Which episodes of one or more `mvcollect` outputs a command uses, from their manifests, and
//! the temporary directory its output is built in.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use mvdata_schemas::manifest::{EpisodeStatus, MANIFEST, ManifestEntry};

/// Makes the empty, uniquely named temporary directory a command's output `out` is built in
/// (`.<name>.XXXXXX.partial` next to it), to be renamed to `out` once complete.
pub fn partial_dir(out: &Path) -> Result<PathBuf> {
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs_err::create_dir_all(parent)?;
    }
    mvdata_publish::temporary_dir(out)
        .with_context(|| format!("creating a temporary directory next to {}", out.display()))
}

/// The episode filter shared by `mvprep shards` and `mvprep export`.
#[derive(Debug, Clone, Default)]
pub struct Filter {
    /// Also episodes with infractions (failed ones never).
    pub include_infractions: bool,
    /// Only these vehicles.
    pub vehicles: Option<Vec<String>>,
    /// Never these vehicles.
    pub exclude: Vec<String>,
}

/// One selected episode, as its manifest line describes it.
#[derive(Debug, Clone)]
pub struct Selected {
    pub episode: String,
    pub path: PathBuf,
    pub vehicle: String,
    pub town: String,
    pub route_index: u64,
    pub seed: u64,
}

fn manifest_entries(dir: &Path) -> Result<Vec<ManifestEntry>> {
    let path = dir.join(MANIFEST);
    let text = fs_err::read_to_string(&path)
        .with_context(|| format!("{} is not an mvcollect output", dir.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, l)| {
            serde_json::from_str(l).with_context(|| {
                format!("{}: line {} is not a manifest entry", path.display(), n + 1)
            })
        })
        .collect()
}

/// The episodes of the manifests of `inputs` that pass `filter`, each once, sorted by name.
pub fn select(inputs: &[PathBuf], filter: &Filter) -> Result<Vec<Selected>> {
    let mut selected: Vec<Selected> = Vec::new();
    let mut seen = BTreeSet::new();
    for dir in inputs {
        for entry in manifest_entries(dir)? {
            let wanted = match entry.status {
                EpisodeStatus::Clean => true,
                EpisodeStatus::Infraction => filter.include_infractions,
                EpisodeStatus::Failed => false,
            };
            if !wanted
                || filter.exclude.contains(&entry.vehicle)
                || filter
                    .vehicles
                    .as_ref()
                    .is_some_and(|v| !v.contains(&entry.vehicle))
                || !seen.insert(entry.episode.clone())
            {
                continue;
            }
            selected.push(Selected {
                path: dir.join(&entry.path),
                town: entry.town,
                route_index: entry.route_index as u64,
                seed: entry.seed,
                episode: entry.episode,
                vehicle: entry.vehicle,
            });
        }
    }
    selected.sort_by(|a, b| a.episode.cmp(&b.episode));
    Ok(selected)
}
