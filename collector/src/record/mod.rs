//! Recording an episode to one MCAP file: the writer (atomic, deterministic), the message
//! conversions (Foxglove schemas for sensors and scene, `mv.*` protobuf for the rest), TransFuser++
//! target points, the stop lines around the ego, and the recorder that turns every step into
//! messages.

pub mod jpeg;
pub mod messages;
pub mod recorder;
pub mod stop_lines;
pub mod targets;
pub mod topics;
pub mod writer;
