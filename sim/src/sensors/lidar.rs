//! A spinning LiDAR with the TransFuser++ defaults (64 channels from -30 to +10 degrees, 85 m,
//! 600,000 points/s at 10 Hz: about 60,000 rays per 360-degree sweep), mounted on the vehicle.
//! Each recorded frame gets one whole sweep, taken at the frame's instant. Points are in the ego
//! frame (x forward, y left, z up, origin on the ground below the box centre), with CARLA's
//! intensity model exp(-0.004 x distance), and optional seeded drop-out.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Pose2;
use crate::geometry::Vec2;

use super::cast::{AzimuthBins, Span, column_spans, first_hit};
use super::world::Prism;

/// CARLA's atmospheric attenuation of LiDAR intensity, 1/m.
const ATTENUATION_PER_M: f64 = 0.004;

/// LiDAR settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LidarConfig {
    pub channels: usize,
    pub upper_fov_deg: f64,
    pub lower_fov_deg: f64,
    pub range_m: f64,
    pub points_per_second: f64,
    pub rotation_hz: f64,
    /// Share of points dropped at random (seeded), 0 for none.
    pub dropout: f64,
    /// Position on the vehicle: x, y from the box centre, z above the ground, m.
    pub mount_m: [f64; 3],
}

impl LidarConfig {
    /// TransFuser++'s LiDAR at a mount.
    pub fn transfuser(mount_m: [f64; 3]) -> Self {
        LidarConfig {
            channels: 64,
            upper_fov_deg: 10.0,
            lower_fov_deg: -30.0,
            range_m: 85.0,
            points_per_second: 600_000.0,
            rotation_hz: 10.0,
            dropout: 0.0,
            mount_m,
        }
    }

    /// Columns (azimuth steps) of one full sweep.
    pub fn columns(&self) -> usize {
        (self.points_per_second / self.rotation_hz / self.channels as f64)
            .round()
            .max(1.0) as usize
    }

    /// Elevation of each channel, rad, from the lowest.
    pub fn elevations_rad(&self) -> Vec<f64> {
        let n = self.channels;
        (0..n)
            .map(|i| {
                let f = if n > 1 {
                    i as f64 / (n - 1) as f64
                } else {
                    0.5
                };
                (self.lower_fov_deg + f * (self.upper_fov_deg - self.lower_fov_deg)).to_radians()
            })
            .collect()
    }
}

/// One point: position in the ego frame (m) and intensity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LidarPoint {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub intensity: f32,
}

/// A deterministic hash to [0, 1) for drop-out, independent of thread scheduling.
fn unit_hash(seed: u64, column: usize, channel: usize) -> f64 {
    let mut x = seed ^ ((column as u64) << 32) ^ channel as u64;
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// Casts one sweep from the ego pose; points come column by column (azimuth increasing from
/// straight ahead, counter-clockwise), channels from the lowest, misses left out.
pub fn scan(
    config: &LidarConfig,
    prisms: &[Prism],
    ego: Pose2,
    dropout_seed: u64,
) -> Vec<LidarPoint> {
    let columns = config.columns();
    let channels = config.channels;
    let forward = Vec2::from_heading(ego.yaw_rad);
    let left = Vec2::new(-forward.y, forward.x);
    let [mx, my, mz] = config.mount_m;
    let origin = ego.position + forward * mx + left * my;
    let bins = AzimuthBins::new(origin, prisms, config.range_m, columns.min(2048));
    let slopes: Vec<(f64, f64)> = config
        .elevations_rad()
        .iter()
        .map(|e| (e.tan(), e.cos()))
        .collect();
    let mut slots = vec![
        LidarPoint {
            x: f32::NAN,
            y: 0.0,
            z: 0.0,
            intensity: 0.0
        };
        columns * channels
    ];
    slots.par_chunks_mut(channels).enumerate().for_each_init(
        Vec::<Span>::new,
        |spans, (c, column)| {
            let azimuth_ego = std::f64::consts::TAU * c as f64 / columns as f64;
            let (sin_a, cos_a) = azimuth_ego.sin_cos();
            let azimuth_world = ego.yaw_rad + azimuth_ego;
            let dir = Vec2::from_heading(azimuth_world);
            column_spans(
                origin,
                dir,
                config.range_m,
                bins.candidates(azimuth_world),
                prisms,
                spans,
            );
            for (k, (&(slope, cos_e), slot)) in slopes.iter().zip(column.iter_mut()).enumerate() {
                // Horizontal reach of the range along this channel.
                let max_t = config.range_m * cos_e;
                let Some(t) = first_hit(spans, prisms, mz, slope, max_t).t() else {
                    continue;
                };
                if config.dropout > 0.0 && unit_hash(dropout_seed, c, k) < config.dropout {
                    continue;
                }
                let distance = t / cos_e;
                *slot = LidarPoint {
                    x: (mx + t * cos_a) as f32,
                    y: (my + t * sin_a) as f32,
                    z: (mz + slope * t) as f32,
                    // Computed in f32, the precision it is stored in.
                    intensity: (-(ATTENUATION_PER_M * distance) as f32).exp(),
                };
            }
        },
    );
    slots.retain(|p| !p.x.is_nan());
    slots
}
