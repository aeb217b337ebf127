//! A tiny but complete episode file, written with `mcap::Writer` and the wire types of
//! `mvdata_schemas`: a car driving straight along +x at 5 m/s for `steps` 20 Hz steps. Used by
//! the tests and the fuzz targets (it is not part of the pipeline).

use mvdata_schemas::topics;
use std::collections::BTreeMap;
use std::path::Path;

use mvdata_schemas::proto::foxglove_messages as fg;
use mvdata_schemas::proto::{FoxgloveEncode, MV_DESCRIPTOR_SET, mv};
use prost::Message;

/// What the fixture contains.
#[derive(Debug, Clone)]
pub struct Options {
    pub steps: u64,
    pub physics: bool,
    pub sensors: bool,
    pub topics_prefix: &'static str,
    /// A step whose `/ego/state` says a time 1 s early (an episode going back in time).
    pub rewound_step: Option<u64>,
    /// From this time on the ego stands (a wait at a light), s.
    pub stand_from_s: Option<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            steps: 200,
            physics: true,
            sensors: true,
            topics_prefix: "",
            rewound_step: None,
            stand_from_s: None,
        }
    }
}

/// Writes the episode file.
pub fn write_episode(path: &Path, vehicle: &str, options: &Options) {
    std::fs::write(path, episode_bytes(vehicle, options)).unwrap();
}

/// The episode file's bytes.
pub fn episode_bytes(vehicle: &str, options: &Options) -> Vec<u8> {
    let profile = mvdata_schemas::catalogue()
        .iter()
        .find(|p| p.id == vehicle)
        .unwrap();
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    let mut channels: BTreeMap<String, u16> = BTreeMap::new();
    let mut seq = 0;
    // The schema of an mv message: its type's name and the descriptor set.
    fn mvs<T: prost::Name>() -> (String, &'static [u8]) {
        (T::full_name(), MV_DESCRIPTOR_SET)
    }
    let mut put =
        |w: &mut mcap::Writer<_>, topic: &str, schema: (String, &[u8]), t: u64, data: Vec<u8>| {
            let topic = format!("{}{topic}", options.topics_prefix);
            let id = *channels.entry(topic.clone()).or_insert_with(|| {
                let s = w.add_schema(&schema.0, "protobuf", schema.1).unwrap();
                w.add_channel(s, &topic, "protobuf", &BTreeMap::new())
                    .unwrap()
            });
            seq += 1;
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: id,
                    sequence: seq,
                    log_time: t,
                    publish_time: t,
                },
                &data,
            )
            .unwrap();
        };

    if options.physics {
        let v = mvdata_schemas::PhysicsLayout::default()
            .vector(profile)
            .unwrap();
        let msg = mv::VehiclePhysics {
            id: profile.id.clone(),
            role: profile.role.as_str().into(),
            physics_vector: v.values,
            physics_mask: v.mask.iter().map(|m| *m as u32).collect(),
            profile_toml: mvdata_schemas::catalogue::to_toml(std::slice::from_ref(profile)),
            ..Default::default()
        };
        put(
            &mut w,
            topics::VEHICLE_PHYSICS,
            mvs::<mv::VehiclePhysics>(),
            0,
            msg.encode_to_vec(),
        );
    }
    let grid_schema = fg::Grid::get_schema().unwrap();
    let image_schema = fg::CompressedImage::get_schema().unwrap();
    for step in 0..options.steps {
        let t = step * 50_000_000;
        let time_s = step as f64 * 0.05;
        let state = mv::EgoState {
            time_s: if options.rewound_step == Some(step) {
                time_s - 1.0
            } else {
                time_s
            },
            position_world_m: Some(mv::Vec2 {
                x: 100.0 + 5.0 * options.stand_from_s.map_or(time_s, |s| time_s.min(s)),
                y: 20.0,
            }),
            speed_mps: if options.stand_from_s.is_some_and(|s| time_s >= s) {
                0.0
            } else {
                5.0
            },
            ..Default::default()
        };
        put(
            &mut w,
            topics::EGO_STATE,
            mvs::<mv::EgoState>(),
            t,
            state.encode_to_vec(),
        );
        put(
            &mut w,
            topics::EGO_CONTROL,
            mvs::<mv::EgoControl>(),
            t,
            mv::EgoControl {
                time_s,
                throttle: 0.3,
                ..Default::default()
            }
            .encode_to_vec(),
        );
        let target = mv::RouteTarget {
            time_s,
            target_point_ego_m: Some(mv::Vec2 { x: 20.0, y: 0.0 }),
            command: 4,
            ..Default::default()
        };
        put(
            &mut w,
            topics::ROUTE_TARGET,
            mvs::<mv::RouteTarget>(),
            t,
            target.encode_to_vec(),
        );
        if options.sensors && step % 5 == 0 {
            let rgb = fg::CompressedImage {
                format: "jpeg".into(),
                data: vec![0xff, 0xd8, 0xff, 0xd9].into(),
                ..Default::default()
            };
            put(
                &mut w,
                topics::CAMERA_RGB,
                (image_schema.name.clone(), &image_schema.data),
                t,
                rgb.encode_to_vec(),
            );
            let mut data = vec![0u8; 2 * 256 * 256];
            data[2 * (128 * 256 + 128) + 1] = (step % 6) as u8;
            let grid = fg::Grid {
                column_count: 256,
                cell_stride: 2,
                row_stride: 512,
                data: data.into(),
                ..Default::default()
            };
            put(
                &mut w,
                topics::LIDAR_BEV,
                (grid_schema.name.clone(), &grid_schema.data),
                t,
                grid.encode_to_vec(),
            );
        }
    }
    let summary = mv::EpisodeSummary {
        vehicle: vehicle.into(),
        status: "clean".into(),
        ..Default::default()
    };
    put(
        &mut w,
        topics::EPISODE_SUMMARY,
        mvs::<mv::EpisodeSummary>(),
        options.steps * 50_000_000,
        summary.encode_to_vec(),
    );
    w.finish().unwrap();
    w.into_inner().into_inner()
}

/// An mvcollect-like output directory: episodes and a manifest listing them as clean.
pub fn output_dir(root: &Path, episodes: &[(&str, &str)]) {
    std::fs::create_dir_all(root.join("episodes")).unwrap();
    let mut lines = String::new();
    for (episode, vehicle) in episodes {
        let entry = mvdata_schemas::ManifestEntry {
            episode: episode.to_string(),
            path: format!("episodes/{episode}.mcap"),
            vehicle: vehicle.to_string(),
            town: "fixture".into(),
            route_index: 0,
            seed: 0,
            status: mvdata_schemas::EpisodeStatus::Clean,
            frames: 0,
            route_completion: 100.0,
            infraction_penalty: 1.0,
            driving_score: 100.0,
            sha256: String::new(),
            bytes: 0,
            attempts: 1,
            error: None,
        };
        lines.push_str(&serde_json::to_string(&entry).unwrap());
        lines.push('\n');
    }
    std::fs::write(root.join("manifest.jsonl"), lines).unwrap();
}

/// Applies fuzzer edits to episode bytes: 5-byte groups (u32 offset, xor byte), then an
/// optional u16 cut. Shared by the `episode` fuzz target and its regression tests.
pub fn apply_edits(bytes: &mut Vec<u8>, edits: &[u8]) {
    let mut groups = edits.chunks_exact(5);
    for edit in &mut groups {
        let offset =
            u32::from_le_bytes([edit[0], edit[1], edit[2], edit[3]]) as usize % bytes.len();
        bytes[offset] ^= edit[4];
    }
    if let [a, b, ..] = groups.remainder() {
        let cut = u16::from_le_bytes([*a, *b]) as usize % bytes.len();
        bytes.truncate(cut);
    }
}
