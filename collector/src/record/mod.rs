//! Recording an episode to one MCAP file: the writer (atomic, deterministic), the message
//! conversions (Foxglove schemas for sensors and scene, `mv.*` protobuf for the rest), TransFuser++
//! target points, the stop lines around the ego, and the recorder that turns every step into
//! messages.

pub mod jpeg;
pub mod messages;
pub mod recorder;
pub mod stop_lines;
pub mod targets;
pub mod writer;

use std::path::PathBuf;

/// Why an episode file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error(transparent)]
    Write(#[from] writer::WriteError),
    #[error("reading {}", path.display())]
    Net {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Reading the scene (the traffic lights) for a sensor frame.
    #[error(transparent)]
    Traffic(#[from] mvdata_traffic::TrafficError),
    #[error(transparent)]
    Profile(#[from] mvdata_schemas::ProfileError),
    #[error("JPEG encoding")]
    Jpeg(#[from] turbojpeg::Error),
    #[error("the sensor settings do not serialise")]
    Json(#[from] serde_json::Error),
}
