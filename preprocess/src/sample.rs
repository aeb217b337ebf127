//! One training sample and its MessagePack encoding. Arrays are maps `{dtype, shape, data}`
//! with little-endian bytes, so any language can read them without mvdata's code.

use serde::{Deserialize, Serialize};

pub use mvdata_schemas::Array;

/// What a trainer gets per sample (docs/shards.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// The recorded camera JPEG, not re-encoded.
    #[serde(with = "serde_bytes")]
    pub rgb_jpeg: Vec<u8>,
    /// uint8 [2, 256, 256]: channel 0 at ground level, 1 above; row 0 front, column 0 left.
    pub lidar_bev: Array,
    /// float32 [pred_len, 2]: future positions in this sample's ego frame (x forward, y left).
    pub waypoints: Array,
    /// float32 [2]: the route target point in the ego frame.
    pub target_point: Array,
    /// RoadOption of the target point: 1 left, 2 right, 3 straight, 4 follow, 5/6 lane change.
    pub command: u32,
    /// m/s.
    pub speed: f32,
    /// float32 [3]: throttle, steer, brake.
    pub control: Array,
    /// float32 [D]: the normalised physics vector (padded entries 0).
    pub physics: Array,
    /// uint8 [D]: 1 real, 0 padded.
    pub physics_mask: Array,
    /// float32 [D]: the raw physics vector.
    pub physics_raw: Array,
    pub vehicle: String,
    pub episode: String,
    /// Index of the 4 Hz sensor frame in the episode.
    pub frame: u32,
    pub time_s: f64,
    /// float32 [H, W] depth in metres, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<Array>,
    /// uint8 [H, W] CARLA class ids, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub semantic: Option<Array>,
}

impl Sample {
    /// Appends the sample's MessagePack (a map with field names) to `out`.
    pub fn write_msgpack(&self, out: &mut Vec<u8>) {
        rmp_serde::encode::write_named(out, self)
            .expect("a sample is plain data and always serialises");
    }

    pub fn from_msgpack(bytes: &[u8]) -> Result<Sample, rmp_serde::decode::Error> {
        rmp_serde::from_slice(bytes)
    }
}
