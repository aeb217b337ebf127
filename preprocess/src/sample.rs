//! One training sample and its MessagePack encoding. Arrays are maps `{dtype, shape, data}`
//! with little-endian bytes, so any language can read them without mvdata's code.

use serde::{Deserialize, Serialize};

pub use mvdata_schemas::Array;
use mvdata_schemas::privileged::PrivilegedFields;

/// What a trainer gets per sample (docs/shards.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// The recorded camera JPEG, not re-encoded (none from episodes recorded without the
    /// camera).
    #[serde(with = "serde_bytes", default, skip_serializing_if = "Option::is_none")]
    pub rgb_jpeg: Option<Vec<u8>>,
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
    /// The privileged fields (docs/shards.md), in episodes recorded with `/privileged`: the
    /// next signal's state (0 none within 100 m, 1 green, 2 yellow, 3 red) ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_state: Option<u32>,
    /// ... and the distance from the front bumper to its stop line (100 when none), m;
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_distance_m: Option<f32>,
    /// float32 `[32, 8]` road users and their uint8 `[32]` mask;
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actors: Option<Array>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actors_mask: Option<Array>,
    /// float32 [K, 2] dense route points ahead, ego frame;
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route: Option<Array>,
    /// the lane's speed limit, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_limit_mps: Option<f32>,
    /// float32 [H, W] depth in metres, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<Array>,
    /// uint8 [H, W] CARLA class ids, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub semantic: Option<Array>,
}

impl Sample {
    /// Sets the privileged fields.
    pub fn with_privileged(mut self, fields: Option<PrivilegedFields>) -> Sample {
        if let Some(f) = fields {
            self.light_state = Some(f.light_state);
            self.light_distance_m = Some(f.light_distance_m);
            self.actors = Some(f.actors);
            self.actors_mask = Some(f.actors_mask);
            self.route = Some(f.route);
            self.speed_limit_mps = Some(f.speed_limit_mps);
        }
        self
    }

    /// Appends the sample's MessagePack (a map with field names) to `out`.
    pub fn write_msgpack(&self, out: &mut Vec<u8>) {
        rmp_serde::encode::write_named(out, self)
            .expect("a sample is plain data and always serialises");
    }

    pub fn from_msgpack(bytes: &[u8]) -> Result<Sample, rmp_serde::decode::Error> {
        rmp_serde::from_slice(bytes)
    }
}

/// The fields of a sample, in order (index.json lists them; the privileged ones only from
/// episodes that record them, `depth` and `semantic` only when asked for).
pub const FIELDS: [&str; 22] = [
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
    "light_state",
    "light_distance_m",
    "actors",
    "actors_mask",
    "route",
    "speed_limit_mps",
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
            rgb_jpeg: Some(vec![1]),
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
            light_state: Some(1),
            light_distance_m: Some(3.0),
            actors: Some(a()),
            actors_mask: Some(a()),
            route: Some(a()),
            speed_limit_mps: Some(8.0),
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
