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
    /// float32 `[2]`: the route target point in the ego frame.
    pub target_point: Array,
    /// RoadOption of the target point: 1 left, 2 right, 3 straight, 4 follow, 5/6 lane change.
    pub command: u32,
    /// m/s.
    pub speed: f32,
    /// float32 `[3]`: throttle, steer, brake.
    pub control: Array,
    /// float32 `[D]`: the normalised physics vector (padded entries 0).
    pub physics: Array,
    /// uint8 `[D]`: 1 real, 0 padded.
    pub physics_mask: Array,
    /// float32 `[D]`: the raw physics vector.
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

/// The fields of a sample, in order (index.json lists them; `depth` and `semantic` only when
/// asked for).
pub const FIELDS: [&str; 16] = [
    "rgb_jpeg",
    "lidar_bev",
    "waypoints",
    "target_point",
    "command",
    "speed",
    "control",
    "physics",
    "physics_mask",
    "physics_raw",
    "vehicle",
    "episode",
    "frame",
    "time_s",
    "depth",
    "semantic",
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_listed_fields_are_the_samples_own_in_order() {
        let a = || Array::u8(&[1], vec![0]);
        let sample = Sample {
            rgb_jpeg: vec![1],
            lidar_bev: a(),
            waypoints: a(),
            target_point: a(),
            command: 4,
            speed: 0.0,
            control: a(),
            physics: a(),
            physics_mask: a(),
            physics_raw: a(),
            vehicle: "v".into(),
            episode: "e".into(),
            frame: 0,
            time_s: 0.0,
            depth: Some(a()),
            semantic: Some(a()),
        };
        let mut bytes = Vec::new();
        sample.write_msgpack(&mut bytes);
        // rmp_serde writes the map in field order: read its keys in that order.
        let map: OrderedMap = rmp_serde::from_slice(&bytes).unwrap();
        let keys: Vec<String> = map.0.into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, FIELDS);
    }

    /// A map's entries in their written order.
    struct OrderedMap(Vec<(String, serde::de::IgnoredAny)>);

    impl<'de> serde::Deserialize<'de> for OrderedMap {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> serde::de::Visitor<'de> for V {
                type Value = OrderedMap;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("a map")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(
                    self,
                    mut m: A,
                ) -> Result<OrderedMap, A::Error> {
                    let mut out = Vec::new();
                    while let Some(entry) = m.next_entry::<String, serde::de::IgnoredAny>()? {
                        out.push(entry);
                    }
                    Ok(OrderedMap(out))
                }
            }
            d.deserialize_map(V)
        }
    }
}
