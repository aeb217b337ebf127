//! The sensor rig of one vehicle: its LiDAR and camera at the profile's mounts, over the
//! episode's static world, producing one frame of every sensor at a time.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::Pose2;
use crate::scene::{LightState, NearbyActor};
use mvdata_schemas::VehicleProfile;

use super::bev;
use super::camera::{self, CameraConfig, CameraImage};
use super::lidar::{self, LidarConfig, LidarPoint};
use super::world::StaticWorld;

/// Sensor settings of a rig.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RigConfig {
    pub lidar: LidarConfig,
    pub camera: CameraConfig,
    /// Also TransFuser++'s augmented camera (the front camera shifted and turned per frame).
    pub augmented_camera: bool,
    /// The camera's RGB with the episode's exposure and noise (`Look::expose`), an
    /// augmentation; depth and semantics are never touched.
    #[serde(default)]
    pub camera_noise: bool,
    /// The cameras are drawn and recorded (no: only the LiDAR, its BEV and the BEV label).
    #[serde(default = "yes")]
    pub camera_on: bool,
}

fn yes() -> bool {
    true
}

impl RigConfig {
    /// The TransFuser++ rig at a vehicle's mounts, its LiDAR's rays hitting the vehicle's own
    /// box.
    pub fn transfuser(profile: &VehicleProfile) -> RigConfig {
        let mounts = profile.sensor_mounts();
        let e = &profile.extent;
        RigConfig {
            lidar: LidarConfig {
                own_body_m: Some([e.length_m, e.width_m, e.height_m]),
                ..LidarConfig::transfuser(mounts.lidar_m)
            },
            camera: CameraConfig::transfuser(mounts.camera_m),
            augmented_camera: true,
            camera_noise: false,
            camera_on: true,
        }
    }
}

/// Everything the sensors produced at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorFrame {
    pub points: Vec<LidarPoint>,
    pub bev: Vec<u8>,
    pub image: CameraImage,
}

/// A rig over a world.
#[derive(Debug, Clone)]
pub struct SensorRig {
    pub config: RigConfig,
    pub world: StaticWorld,
}

/// Which sensors a capture draws.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Draw {
    pub camera: bool,
    pub lidar: bool,
}

/// What the drawn sensors produced at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct PartialFrame {
    /// The LiDAR sweep and its BEV histogram.
    pub lidar: Option<(Vec<LidarPoint>, Vec<u8>)>,
    pub image: Option<CameraImage>,
}

impl SensorRig {
    /// One frame of every sensor. `light_states` maps traffic-light ids to SUMO state strings.
    pub fn capture(
        &self,
        ego: Pose2,
        vehicles: &[NearbyActor],
        light_states: &BTreeMap<String, String>,
        lidar_seed: u64,
    ) -> SensorFrame {
        let all = Draw {
            camera: true,
            lidar: true,
        };
        let frame = self.capture_some(ego, vehicles, light_states, lidar_seed, all);
        let (points, bev) = frame.lidar.expect("the LiDAR was drawn");
        SensorFrame {
            points,
            bev,
            image: frame.image.expect("the camera was drawn"),
        }
    }

    /// One frame of the sensors `draw` names (none: nothing is drawn).
    pub fn capture_some(
        &self,
        ego: Pose2,
        vehicles: &[NearbyActor],
        light_states: &BTreeMap<String, String>,
        lidar_seed: u64,
        draw: Draw,
    ) -> PartialFrame {
        if !draw.camera && !draw.lidar {
            return PartialFrame {
                lidar: None,
                image: None,
            };
        }
        let light = |tls: &str, index: usize| {
            light_states
                .get(tls)
                .and_then(|s| s.chars().nth(index))
                .map_or(LightState::Off, LightState::from_sumo)
        };
        let prisms = self.world.frame_prisms(vehicles, &light, ego.position);
        let lidar = draw.lidar.then(|| {
            let points = lidar::scan(&self.config.lidar, &prisms, ego, lidar_seed);
            let bev = bev::histogram(&points);
            (points, bev)
        });
        let image = draw.camera.then(|| {
            let c = &self.config.camera;
            let mut image = CameraImage::new(c.width, c.height);
            camera::render(c, &self.world, &prisms, ego, &mut image);
            image
        });
        PartialFrame { lidar, image }
    }
}
