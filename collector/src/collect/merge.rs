//! `mvcollect merge PART... -o OUT`: the parts of one plan (the output directories of
//! `mvcollect run --shard I/N`) as one collection. Every part's `run.json`, manifest and
//! episode SHA-256 are checked first; then OUT gets one manifest in plan order and a `run.json`
//! of the whole plan, the same bytes a one-machine run of the plan writes. The episodes stay
//! in their parts (the manifest points at them) or, with `--move`, are moved into OUT/episodes.

use mvdata_schemas::EpisodeStatus;
use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use crate::record::writer::hash_file;

use super::manifest::{self, MANIFEST, ManifestEntry};
use super::run_record::{RUN_FILE, RunRecord, RunRecordError};

/// Why parts do not merge. Every variant names the part (and the episode) it is about.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    #[error("{part}: no {RUN_FILE} (not the output of `mvcollect run` or a collection)")]
    NotAPart { part: String },
    #[error(transparent)]
    Record(#[from] RunRecordError),
    #[error("{part} is {found}, but {first} is {expected}: parts of different plans")]
    DifferentPlans {
        part: String,
        found: String,
        first: String,
        expected: String,
    },
    #[error("{part} and {other} both hold shard {index}/{count}")]
    DuplicateShard {
        part: String,
        other: String,
        index: usize,
        count: usize,
    },
    #[error("shard(s) {missing:?} of {count} missing: no part given holds them")]
    MissingShards { missing: Vec<usize>, count: usize },
    #[error(
        "{part}: {done} of {jobs} episodes in its manifest, {episode} is not; finish it with `mvcollect run --resume`"
    )]
    Unfinished {
        part: String,
        done: usize,
        jobs: usize,
        episode: String,
    },
    #[error("{part}: episode {episode}: {reason}")]
    Corrupt {
        part: String,
        episode: String,
        reason: String,
    },
    #[error("{out} already holds a collection ({MANIFEST})")]
    OutputExists { out: String },
    #[error("{path}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> MergeError + '_ {
    move |source| MergeError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// What a merge did.
#[derive(Debug, Clone)]
pub struct Merged {
    pub parts: usize,
    pub entries: Vec<ManifestEntry>,
    pub moved: usize,
}

struct Part {
    dir: PathBuf,
    record: RunRecord,
    entries: BTreeMap<String, ManifestEntry>,
}

/// Checks the parts (every episode's size and SHA-256 first), then moves the episodes if asked
/// and writes OUT's run record and manifest (each atomically; the manifest last). A merge that stopped half-way
/// (`--move`) runs again to the same result.
pub fn merge(parts: &[PathBuf], out: &Path, move_files: bool) -> Result<Merged, MergeError> {
    if out.join(MANIFEST).exists() {
        return Err(MergeError::OutputExists {
            out: out.display().to_string(),
        });
    }
    let parts = read_parts(parts)?;
    let record = &parts[0].record;
    let episodes = out.join("episodes");

    // 1. Check: (plan line, entry, where its file is now) for every episode of every part.
    let mut checked: Vec<(usize, ManifestEntry, Option<PathBuf>)> = Vec::new();
    for part in &parts {
        for (k, episode) in part.record.episodes.iter().enumerate() {
            let Some(entry) = part.entries.get(episode) else {
                return Err(MergeError::Unfinished {
                    part: part.dir.display().to_string(),
                    done: part.entries.len(),
                    jobs: part.record.episodes.len(),
                    episode: episode.clone(),
                });
            };
            let file = if entry.status == EpisodeStatus::Failed {
                None
            } else {
                Some(check_file(part, entry, &episodes, move_files)?)
            };
            checked.push((part.record.plan_line(k), entry.clone(), file));
        }
    }

    // 2. Move or point at the files, then publish the manifest and the run record.
    std::fs::create_dir_all(&episodes).map_err(io(&episodes))?;
    let out_abs = std::fs::canonicalize(out).map_err(io(out))?;
    let mut slots: Vec<Option<ManifestEntry>> = vec![None; record.plan_jobs];
    let mut moved = 0;
    for (line, mut entry, file) in checked {
        if let Some(found) = file {
            let name = file_name(&entry.path);
            if move_files {
                let target = episodes.join(&name);
                if found != target {
                    std::fs::rename(&found, &target).map_err(io(&found))?;
                    moved += 1;
                }
                entry.path = format!("episodes/{name}");
            } else {
                let abs = std::fs::canonicalize(&found).map_err(io(&found))?;
                entry.path = relative_path(&out_abs, &abs);
            }
        }
        slots[line] = Some(entry);
    }
    // Every shard is there and complete, so every slot is filled.
    let entries: Vec<ManifestEntry> = slots.into_iter().flatten().collect();
    assert_eq!(
        entries.len(),
        record.plan_jobs,
        "complete shards fill the plan"
    );
    let whole = RunRecord {
        shard_index: 0,
        shard_count: 1,
        episodes: entries.iter().map(|e| e.episode.clone()).collect(),
        ..record.clone()
    };
    // The manifest last: once it is there, the merge is done.
    whole.write(out).map_err(io(&out.join(RUN_FILE)))?;
    manifest::rewrite(&out.join(MANIFEST), &entries).map_err(io(&out.join(MANIFEST)))?;
    Ok(Merged {
        parts: parts.len(),
        entries,
        moved,
    })
}

/// Where an episode's file is, once its size and SHA-256 match its manifest line. With
/// `--move`, a file a stopped merge already moved into OUT counts where it went.
fn check_file(
    part: &Part,
    entry: &ManifestEntry,
    episodes: &Path,
    move_files: bool,
) -> Result<PathBuf, MergeError> {
    let source = part.dir.join(&entry.path);
    let moved = episodes.join(file_name(&entry.path));
    let found = if !source.exists() && move_files && moved.exists() {
        moved
    } else {
        source
    };
    let corrupt = |reason: String| MergeError::Corrupt {
        part: part.dir.display().to_string(),
        episode: entry.episode.clone(),
        reason,
    };
    match hash_file(&found) {
        Ok((bytes, sha)) if sha == entry.sha256 && bytes == entry.bytes => Ok(found),
        Ok((bytes, sha)) => Err(corrupt(format!(
            "{}: {bytes} bytes with SHA-256 {sha}, but the manifest says {} bytes with {}",
            found.display(),
            entry.bytes,
            entry.sha256
        ))),
        Err(e) => Err(corrupt(format!("{}: {e}", found.display()))),
    }
}

/// Every part's record and manifest, checked to be one plan's complete set of shards.
fn read_parts(dirs: &[PathBuf]) -> Result<Vec<Part>, MergeError> {
    let mut parts: Vec<Part> = Vec::new();
    for dir in dirs {
        let record = RunRecord::read(dir)?.ok_or_else(|| MergeError::NotAPart {
            part: dir.display().to_string(),
        })?;
        if let Some(first) = parts.first() {
            let same_plan = record.plan_sha256 == first.record.plan_sha256
                && record.plan_jobs == first.record.plan_jobs
                && record.shard_count == first.record.shard_count;
            if !same_plan {
                return Err(MergeError::DifferentPlans {
                    part: dir.display().to_string(),
                    found: record.describe(),
                    first: first.dir.display().to_string(),
                    expected: first.record.describe(),
                });
            }
        }
        if let Some(other) = parts
            .iter()
            .find(|p| p.record.shard_index == record.shard_index)
        {
            return Err(MergeError::DuplicateShard {
                part: dir.display().to_string(),
                other: other.dir.display().to_string(),
                index: record.shard_index,
                count: record.shard_count,
            });
        }
        let path = dir.join(MANIFEST);
        let entries = manifest::read(&path)
            .map_err(io(&path))?
            .into_iter()
            .map(|e| (e.episode.clone(), e))
            .collect();
        parts.push(Part {
            dir: dir.clone(),
            record,
            entries,
        });
    }
    let Some(first) = parts.first() else {
        return Err(MergeError::MissingShards {
            missing: vec![0],
            count: 1,
        });
    };
    let count = first.record.shard_count;
    let missing: Vec<usize> = (0..count)
        .filter(|i| !parts.iter().any(|p| p.record.shard_index == *i))
        .collect();
    if !missing.is_empty() {
        return Err(MergeError::MissingShards { missing, count });
    }
    Ok(parts)
}

fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or_else(|| path.to_owned(), |n| n.to_string_lossy().into_owned())
}

/// `to` (absolute) relative to the directory `from` (absolute), with `..` where needed.
fn relative_path(from: &Path, to: &Path) -> String {
    let from: Vec<Component> = from.components().collect();
    let to: Vec<Component> = to.components().collect();
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    let mut out = PathBuf::new();
    for _ in common..from.len() {
        out.push("..");
    }
    for c in &to[common..] {
        out.push(c.as_os_str());
    }
    out.to_string_lossy().into_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_out_of_the_merged_directory() {
        assert_eq!(
            relative_path(
                Path::new("/d/merged"),
                Path::new("/d/part-0/episodes/a.mcap")
            ),
            "../part-0/episodes/a.mcap"
        );
        assert_eq!(
            relative_path(Path::new("/d"), Path::new("/d/episodes/a.mcap")),
            "episodes/a.mcap"
        );
        assert_eq!(
            relative_path(Path::new("/x/y/z"), Path::new("/a.mcap")),
            "../../../a.mcap"
        );
    }
}
