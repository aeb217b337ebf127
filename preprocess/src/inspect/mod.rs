//! `mvprep rerun`: episodes and training shards as Rerun recordings (`.rrd` files or a live
//! viewer), laid out so the default view is useful without arranging anything
//! (docs/inspection.md). Built only with the `rerun` cargo feature.

mod episode;
mod layout;
mod net;
mod shards;
mod style;

use std::path::{Path, PathBuf};

pub use episode::{EpisodeRecording, log_episode};
pub use net::{RoadLines, road_lines};
pub use shards::{SampleRange, log_samples};

/// Why a recording could not be made.
#[derive(Debug, thiserror::Error)]
pub enum InspectError {
    #[error(transparent)]
    Episode(#[from] crate::episode::EpisodeError),
    #[error("{}: {what}", path.display())]
    Input { path: PathBuf, what: String },
    #[error("the Rerun SDK")]
    Rerun(#[source] Box<dyn std::error::Error + Send + Sync>),
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl InspectError {
    fn rerun(e: impl std::error::Error + Send + Sync + 'static) -> InspectError {
        InspectError::Rerun(Box::new(e))
    }
}

/// Where a recording goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sink {
    /// An `.rrd` file, written under a unique temporary name and renamed once complete.
    File(PathBuf),
    /// A viewer spawned from `rerun` on the PATH (the bootstrap's venv has it).
    Spawn,
}

/// Runs `log` on a recording stream to `sink` with mvdata's application id, the given
/// recording id and layout, and no wall-clock timeline (only simulation time, steps, frames
/// or samples). A file is written under a unique temporary name (`.FILE.XXXXXX.partial`) and
/// renamed once complete; on an error the partial file is removed.
fn record<T>(
    sink: &Sink,
    recording_id: &str,
    blueprint: rerun::blueprint::Blueprint,
    log: impl FnOnce(&rerun::RecordingStream) -> Result<T, InspectError>,
) -> Result<T, InspectError> {
    let builder = rerun::RecordingStreamBuilder::new("mvdata")
        .recording_id(recording_id)
        .recording_name(recording_id)
        .with_default_blueprint(blueprint);
    let (rec, partial) = match sink {
        Sink::File(path) => {
            let partial = partial_path(path)?;
            (
                builder.save(&partial).map_err(InspectError::rerun)?,
                Some(partial),
            )
        }
        Sink::Spawn => (builder.spawn().map_err(InspectError::rerun)?, None),
    };
    rec.set_log_time_enabled(false);
    let result = log(&rec).and_then(|value| {
        rec.flush_blocking().map_err(InspectError::rerun)?;
        Ok(value)
    });
    drop(rec);
    match (result, sink, partial) {
        (Ok(value), Sink::File(path), Some(partial)) => {
            std::fs::rename(&partial, path).map_err(|source| InspectError::Io {
                path: path.clone(),
                source,
            })?;
            Ok(value)
        }
        (Err(e), _, Some(partial)) => {
            let _ = std::fs::remove_file(partial);
            Err(e)
        }
        (result, _, _) => result,
    }
}

/// A new, unique temporary name next to `path` (`.NAME.XXXXXX.partial`) for the recording
/// to be written under.
fn partial_path(path: &Path) -> Result<PathBuf, InspectError> {
    mvdata_publish::temporary_file(path)
        .and_then(|t| t.keep().map_err(|e| e.error))
        .map(|(_, partial)| partial)
        .map_err(|source| InspectError::Io {
            path: path.to_owned(),
            source,
        })
}
