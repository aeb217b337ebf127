//! A spinning LiDAR with the TransFuser++ defaults (64 channels from -30 to +10 degrees, 85 m,
//! 600,000 points/s at 10 Hz: about 60,000 rays per 360-degree sweep), mounted on the vehicle.
//! Each recorded frame gets one whole sweep, taken at the frame's instant. Points are in the ego
//! frame (x forward, y left, z up, origin on the ground below the box centre), with CARLA's
//! intensity model exp(-0.004 x distance), CARLA's drop-off model (the leaderboard's values by
//! default, seeded), optional range noise, and rays that hit the ego's own body as CARLA's do.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::Pose2;
use crate::geometry::Vec2;

use super::cast::{AzimuthBins, Span, column_spans, first_hit};
use super::primitives::Prism;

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
    /// CARLA's drop-off model (`sensor.lidar.ray_cast`): the share of rays dropped at random
    /// before they are cast (`dropoff_general_rate`) ...
    pub dropoff_general_rate: f64,
    /// ... a point whose intensity is above this is always kept (`dropoff_intensity_limit`) ...
    pub dropoff_intensity_limit: f64,
    /// ... one of zero intensity is dropped with this probability, falling linearly to none at
    /// the limit (`dropoff_zero_intensity`). All three seeded.
    pub dropoff_zero_intensity: f64,
    /// Gaussian noise on each point's range, along its ray (CARLA's `noise_stddev`), m; seeded.
    pub noise_stddev_m: f64,
    /// The ego's box (length, width, height), which the rays hit as CARLA's do (its LiDAR
    /// ignores the sensor, not the vehicle it is on); None: they pass through it.
    pub own_body_m: Option<[f64; 3]>,
    /// Position on the vehicle: x, y from the box centre, z above the ground, m.
    pub mount_m: [f64; 3],
}

/// The CARLA leaderboard's LiDAR drop-off settings (its sensor set-up, the values CARLA
/// defaults to as well).
pub const LEADERBOARD_DROPOFF_GENERAL_RATE: f64 = 0.45;
pub const LEADERBOARD_DROPOFF_INTENSITY_LIMIT: f64 = 0.8;
pub const LEADERBOARD_DROPOFF_ZERO_INTENSITY: f64 = 0.4;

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
            dropoff_general_rate: LEADERBOARD_DROPOFF_GENERAL_RATE,
            dropoff_intensity_limit: LEADERBOARD_DROPOFF_INTENSITY_LIMIT,
            dropoff_zero_intensity: LEADERBOARD_DROPOFF_ZERO_INTENSITY,
            noise_stddev_m: 0.0,
            own_body_m: None,
            mount_m,
        }
    }

    /// The same LiDAR with every ray kept and no noise (for exact geometry).
    pub fn without_dropoff(self) -> Self {
        LidarConfig {
            dropoff_general_rate: 0.0,
            dropoff_zero_intensity: 0.0,
            noise_stddev_m: 0.0,
            ..self
        }
    }

    /// Whether CARLA's drop-off keeps a point of `intensity`, given a uniform draw in [0, 1):
    /// always above the intensity limit, else with probability
    /// `1 - zero_intensity x (1 - intensity / limit)`.
    pub fn keeps(&self, intensity: f64, draw: f64) -> bool {
        if intensity > self.dropoff_intensity_limit || self.dropoff_zero_intensity <= 0.0 {
            return true;
        }
        let alpha = self.dropoff_zero_intensity / self.dropoff_intensity_limit;
        draw < alpha * intensity + 1.0 - self.dropoff_zero_intensity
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

/// The grid point coordinates are rounded to, m: 2^-10 (under a millimetre, the precision of
/// the TransFuser++ export's LAZ files). A coordinate on it keeps at most 23 significant bits
/// for |x| < 8192 m, so it is exact in f32, and its low mantissa bits are zero: the episode's
/// point clouds compress by about a quarter more (docs/data-format.md).
pub const POINT_GRID_M: f64 = 1.0 / 1024.0;

/// `v` rounded to the point grid, as f32 (exact: see [`POINT_GRID_M`]).
pub fn on_point_grid(v: f64) -> f32 {
    ((v / POINT_GRID_M).round() * POINT_GRID_M) as f32
}

/// One point: position in the ego frame (m) and intensity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LidarPoint {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub intensity: f32,
}

/// The independent draws a ray takes (each its own hash stream).
#[derive(Clone, Copy)]
enum Draw {
    GeneralDropOff = 0,
    IntensityDropOff = 1,
    NoiseU1 = 2,
    NoiseU2 = 3,
}

/// A deterministic hash to [0, 1) for a ray's draw, independent of thread scheduling.
fn unit_hash(seed: u64, column: usize, channel: usize, draw: Draw) -> f64 {
    let mut x = seed ^ ((column as u64) << 32) ^ channel as u64 ^ ((draw as u64) << 60);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 31;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// A standard normal draw from two uniform ones (Box-Muller).
fn normal(u1: f64, u2: f64) -> f64 {
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Casts one sweep from the ego pose; points come column by column (azimuth increasing from
/// straight ahead, counter-clockwise), channels from the lowest, misses and dropped points left
/// out. `seed` seeds the drop-off and the noise.
pub fn scan(config: &LidarConfig, prisms: &[Prism], ego: Pose2, seed: u64) -> Vec<LidarPoint> {
    match config.own_body_m {
        Some([length_m, width_m, height_m]) => {
            let mut with_body = prisms.to_vec();
            with_body.push(Prism::new(
                ego,
                length_m,
                width_m,
                (0.0, height_m),
                mvdata_schemas::carla::class::VEHICLE,
                [0, 0, 0],
            ));
            scan_prisms(config, &with_body, ego, seed)
        }
        None => scan_prisms(config, prisms, ego, seed),
    }
}

fn scan_prisms(config: &LidarConfig, prisms: &[Prism], ego: Pose2, seed: u64) -> Vec<LidarPoint> {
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
                dir,
                config.range_m,
                bins.candidates(azimuth_world),
                prisms,
                bins.frames(),
                spans,
            );
            for (k, (&(slope, cos_e), slot)) in slopes.iter().zip(column.iter_mut()).enumerate() {
                // Horizontal reach of the range along this channel.
                let max_t = config.range_m * cos_e;
                let draw = |d: Draw| unit_hash(seed, c, k, d);
                if config.dropoff_general_rate > 0.0
                    && draw(Draw::GeneralDropOff) < config.dropoff_general_rate
                {
                    continue;
                }
                let Some(t) = first_hit(spans, prisms, mz, slope, max_t).t() else {
                    continue;
                };
                let distance = t / cos_e;
                // Computed in f32, the precision it is stored in.
                let intensity = (-(ATTENUATION_PER_M * distance) as f32).exp();
                if !config.keeps(f64::from(intensity), draw(Draw::IntensityDropOff)) {
                    continue;
                }
                // Noise moves the point along its ray.
                let t = if config.noise_stddev_m > 0.0 {
                    let noise =
                        config.noise_stddev_m * normal(draw(Draw::NoiseU1), draw(Draw::NoiseU2));
                    (distance + noise).max(0.0) * cos_e
                } else {
                    t
                };
                *slot = LidarPoint {
                    x: on_point_grid(mx + t * cos_a),
                    y: on_point_grid(my + t * sin_a),
                    z: on_point_grid(mz + slope * t),
                    intensity,
                };
            }
        },
    );
    slots.retain(|p| !p.x.is_nan());
    slots
}
