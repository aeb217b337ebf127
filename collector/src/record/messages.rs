//! Conversions from the episode's state to the recorded messages: Foxglove messages for
//! sensors and scene, `mv.*` messages for ego, expert, route, physics and scores.

use mvdata_schemas::proto::foxglove_messages as fg;
use prost::bytes::Bytes;

use mvdata_schemas::proto::mv;
use mvdata_schemas::{PhysicsLayout, VehicleProfile};
use mvdata_sim::Pose2;
use mvdata_sim::geometry::Vec2;
use mvdata_sim::privileged::Privileged;
use mvdata_sim::scene::{ActorKind, LightState, NearbyActor};

use mvdata_schemas::bev::{BEV_CELLS, BEV_CELLS_PER_M, BEV_HALF_EXTENT_M};
use mvdata_sim::sensors::camera::{CameraConfig, CameraImage, CameraShift};
use mvdata_sim::sensors::lidar::LidarPoint;
use mvdata_sim::sensors::shapes::vehicle_color;

use mvdata_schemas::topics::{FRAME_CAMERA, FRAME_CAMERA_AUG, FRAME_EGO, FRAME_LIDAR, FRAME_WORLD};

/// Simulation time as a Foxglove timestamp.
pub fn timestamp(time_ns: u64) -> fg::Timestamp {
    fg::Timestamp::new(
        (time_ns / 1_000_000_000) as u32,
        (time_ns % 1_000_000_000) as u32,
    )
}

fn v3(x: f64, y: f64, z: f64) -> fg::Vector3 {
    fg::Vector3 { x, y, z }
}

/// Rotation about z by a yaw angle.
pub fn yaw_quaternion(yaw_rad: f64) -> fg::Quaternion {
    let (s, c) = (yaw_rad / 2.0).sin_cos();
    fg::Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

/// The camera's optical frame (x right, y down, z forward) relative to the ego frame
/// (x forward, y left, z up): optical x = -ego y, optical y = -ego z, optical z = ego x.
pub const EGO_FROM_OPTICAL: fg::Quaternion = fg::Quaternion {
    x: -0.5,
    y: 0.5,
    z: -0.5,
    w: 0.5,
};

/// A point in the ego frame of a pose.
pub fn to_ego(ego: Pose2, p: Vec2) -> Vec2 {
    ego.to_local(p)
}

pub fn mv_vec2(v: Vec2) -> mv::Vec2 {
    mv::Vec2 { x: v.x, y: v.y }
}

/// world -> ego -> {lidar, camera} transforms.
pub fn transforms(
    time_ns: u64,
    ego: Pose2,
    camera_mount: [f64; 3],
    lidar_mount: [f64; 3],
) -> fg::FrameTransforms {
    let ts = Some(timestamp(time_ns));
    fg::FrameTransforms {
        transforms: vec![
            fg::FrameTransform {
                timestamp: ts,
                parent_frame_id: FRAME_WORLD.into(),
                child_frame_id: FRAME_EGO.into(),
                translation: Some(v3(ego.position.x, ego.position.y, 0.0)),
                rotation: Some(yaw_quaternion(ego.yaw_rad)),
            },
            fg::FrameTransform {
                timestamp: ts,
                parent_frame_id: FRAME_EGO.into(),
                child_frame_id: FRAME_LIDAR.into(),
                translation: Some(v3(lidar_mount[0], lidar_mount[1], lidar_mount[2])),
                rotation: Some(yaw_quaternion(0.0)),
            },
            fg::FrameTransform {
                timestamp: ts,
                parent_frame_id: FRAME_EGO.into(),
                child_frame_id: FRAME_CAMERA.into(),
                translation: Some(v3(camera_mount[0], camera_mount[1], camera_mount[2])),
                rotation: Some(EGO_FROM_OPTICAL),
            },
        ],
    }
}

/// ego -> the augmented camera (its optical frame), for a frame's shift.
pub fn augmented_camera_transform(
    time_ns: u64,
    camera_mount: [f64; 3],
    shift: CameraShift,
) -> fg::FrameTransform {
    fg::FrameTransform {
        timestamp: Some(timestamp(time_ns)),
        parent_frame_id: FRAME_EGO.into(),
        child_frame_id: FRAME_CAMERA_AUG.into(),
        translation: Some(v3(
            camera_mount[0],
            camera_mount[1] + shift.left_m,
            camera_mount[2],
        )),
        rotation: Some(quat_mul(yaw_quaternion(shift.yaw_rad), EGO_FROM_OPTICAL)),
    }
}

/// The Hamilton product a b.
fn quat_mul(a: fg::Quaternion, b: fg::Quaternion) -> fg::Quaternion {
    fg::Quaternion {
        w: a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
        x: a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        y: a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        z: a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
    }
}

pub fn compressed_image(time_ns: u64, jpeg: Vec<u8>) -> fg::CompressedImage {
    fg::CompressedImage {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_CAMERA.into(),
        data: Bytes::from(jpeg),
        format: "jpeg".into(),
    }
}

/// Depth as 32FC1 (little-endian f32 metres along the optical axis).
pub fn depth_image(time_ns: u64, image: &CameraImage) -> fg::RawImage {
    let mut data = vec![0u8; image.depth_m.len() * 4];
    for (bytes, d) in data.chunks_exact_mut(4).zip(&image.depth_m) {
        bytes.copy_from_slice(&d.to_le_bytes());
    }
    fg::RawImage {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_CAMERA.into(),
        width: image.width as u32,
        height: image.height as u32,
        encoding: "32FC1".into(),
        step: (image.width * 4) as u32,
        data: Bytes::from(data),
    }
}

/// Semantic ids as mono8.
pub fn semantic_image(time_ns: u64, image: &CameraImage) -> fg::RawImage {
    fg::RawImage {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_CAMERA.into(),
        width: image.width as u32,
        height: image.height as u32,
        encoding: "mono8".into(),
        step: image.width as u32,
        data: Bytes::copy_from_slice(&image.semantic),
    }
}

pub fn calibration(time_ns: u64, c: &CameraConfig) -> fg::CameraCalibration {
    let f = c.focal_px();
    let (cx, cy) = (c.width as f64 / 2.0, c.height as f64 / 2.0);
    fg::CameraCalibration {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_CAMERA.into(),
        width: c.width as u32,
        height: c.height as u32,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: vec![f, 0.0, cx, 0.0, f, cy, 0.0, 0.0, 1.0],
        r: vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: vec![f, 0.0, cx, 0.0, 0.0, f, cy, 0.0, 0.0, 0.0, 1.0, 0.0],
    }
}

fn field(
    name: &str,
    offset: u32,
    numeric: fg::packed_element_field::NumericType,
) -> fg::PackedElementField {
    fg::PackedElementField {
        name: name.into(),
        offset,
        r#type: numeric as i32,
    }
}

/// Bytes a point takes in `/lidar/points`: x, y, z as little-endian f32, then the intensity as
/// a u8 (0-255 for 0-1).
pub const POINT_STRIDE: usize = 13;

/// A point's intensity (0-1) as its byte: 255 for 1, to the nearest step of 1/255 (CARLA's
/// exp(-0.004 / m x distance) is 0.67 at the LiDAR's 100 m range, so the byte keeps steps of
/// 0.6 m of range or finer).
pub fn intensity_byte(intensity: f32) -> u8 {
    (intensity.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Points in the ego frame, packed `POINT_STRIDE` bytes a point (the points are most of an
/// episode's bytes: 13 instead of four f32's 16).
pub fn point_cloud(time_ns: u64, points: &[LidarPoint]) -> fg::PointCloud {
    use fg::packed_element_field::NumericType;
    let mut data = vec![0u8; points.len() * POINT_STRIDE];
    for (bytes, p) in data.chunks_exact_mut(POINT_STRIDE).zip(points) {
        bytes[0..4].copy_from_slice(&p.x.to_le_bytes());
        bytes[4..8].copy_from_slice(&p.y.to_le_bytes());
        bytes[8..12].copy_from_slice(&p.z.to_le_bytes());
        bytes[12] = intensity_byte(p.intensity);
    }
    fg::PointCloud {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_EGO.into(),
        pose: Some(fg::Pose {
            position: Some(v3(0.0, 0.0, 0.0)),
            orientation: Some(yaw_quaternion(0.0)),
        }),
        point_stride: POINT_STRIDE as u32,
        fields: vec![
            field("x", 0, NumericType::Float32),
            field("y", 4, NumericType::Float32),
            field("z", 8, NumericType::Float32),
            field("intensity", 12, NumericType::Uint8),
        ],
        data: Bytes::from(data),
    }
}

/// The BEV histogram as a Grid in the ego frame: cells interleave (below, above) u8 counts,
/// rows and columns as in `sensors::bev` (row 0 front, column 0 left). The grid's corner is at
/// ego (32, 32) and its axes point along ego -y (columns) and ego -x (rows).
/// A BEV semantic label as a grid of one `class` byte per cell, placed like the LiDAR BEV grid
/// in the frame shifted by `shift` (the augmented one; zero for the ego's own).
pub fn bev_semantic_grid(time_ns: u64, classes: &[u8], shift: CameraShift) -> fg::Grid {
    use fg::packed_element_field::NumericType;
    let cell = 1.0 / BEV_CELLS_PER_M;
    // The grid's corner in the shifted frame, then in the ego frame; the orientation is the
    // LiDAR grid's (see bev_grid) turned by the shift's yaw.
    let (sin, cos) = shift.yaw_rad.sin_cos();
    let (cx, cy) = (BEV_HALF_EXTENT_M, BEV_HALF_EXTENT_M);
    let (hs, hc) = (shift.yaw_rad / 2.0).sin_cos();
    fg::Grid {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_EGO.into(),
        pose: Some(fg::Pose {
            position: Some(v3(
                cos * cx - sin * cy,
                sin * cx + cos * cy + shift.left_m,
                0.0,
            )),
            orientation: Some(fg::Quaternion {
                x: (hc + hs) * std::f64::consts::FRAC_1_SQRT_2,
                y: (hs - hc) * std::f64::consts::FRAC_1_SQRT_2,
                z: 0.0,
                w: 0.0,
            }),
        }),
        column_count: BEV_CELLS as u32,
        cell_size: Some(fg::Vector2 { x: cell, y: cell }),
        row_stride: BEV_CELLS as u32,
        cell_stride: 1,
        fields: vec![field("class", 0, NumericType::Uint8)],
        data: Bytes::copy_from_slice(classes),
    }
}

/// The augmented camera's shift of a frame.
pub fn camera_shift(time_s: f64, shift: CameraShift) -> mv::CameraShift {
    mv::CameraShift {
        time_s,
        left_m: shift.left_m,
        yaw_rad: shift.yaw_rad,
    }
}

pub fn bev_grid(time_ns: u64, bev: &[u8]) -> fg::Grid {
    use fg::packed_element_field::NumericType;
    let n = BEV_CELLS * BEV_CELLS;
    let (below, above) = bev.split_at(n);
    let mut data = vec![0u8; 2 * n];
    for ((cell, b), a) in data.chunks_exact_mut(2).zip(below).zip(above) {
        cell[0] = *b;
        cell[1] = *a;
    }
    let cell = 1.0 / BEV_CELLS_PER_M;
    fg::Grid {
        timestamp: Some(timestamp(time_ns)),
        frame_id: FRAME_EGO.into(),
        pose: Some(fg::Pose {
            position: Some(v3(BEV_HALF_EXTENT_M, BEV_HALF_EXTENT_M, 0.0)),
            // 180 degrees about (1, -1, 0) / sqrt(2): grid x -> ego -y, grid y -> ego -x.
            orientation: Some(fg::Quaternion {
                x: std::f64::consts::FRAC_1_SQRT_2,
                y: -std::f64::consts::FRAC_1_SQRT_2,
                z: 0.0,
                w: 0.0,
            }),
        }),
        column_count: BEV_CELLS as u32,
        cell_size: Some(fg::Vector2 { x: cell, y: cell }),
        row_stride: (2 * BEV_CELLS) as u32,
        cell_stride: 2,
        fields: vec![
            field("below", 0, NumericType::Uint8),
            field("above", 1, NumericType::Uint8),
        ],
        data: Bytes::from(data),
    }
}

fn color(rgb: [u8; 3]) -> fg::Color {
    fg::Color {
        r: rgb[0] as f64 / 255.0,
        g: rgb[1] as f64 / 255.0,
        b: rgb[2] as f64 / 255.0,
        a: 1.0,
    }
}

/// Boxes of nearby vehicles and the lamps of traffic lights, in the world frame; each entity
/// lives until the next sensor frame.
/// A signalised lane's stop line as a scene entity (`stop:<index>`, flat on the road).
#[derive(Debug, Clone, PartialEq)]
pub struct StopLineEntity {
    /// Its index in the episode's list of stop lines (stable for the town).
    pub index: usize,
    pub tls_id: String,
    pub link_index: usize,
    pub lane_id: String,
    pub centre: Vec2,
    /// The direction of travel over the line.
    pub heading_rad: f64,
    pub lane_width_m: f64,
    pub state: LightState,
    /// The signal the ego must obey next governs this line's approach.
    pub affects_ego: bool,
}

/// Stop-line entities are this deep along the lane, m (TransFuser++'s stop lines: 1.5 m).
pub const STOP_LINE_ENTITY_DEPTH_M: f64 = 1.5;

/// The road users (each a cube of its extent, in its colour of the episode's `palette`), the
/// lamps and the stop lines of a frame.
pub fn scene_update(
    time_ns: u64,
    (vehicles, palette): (&[NearbyActor], u32),
    lamps: &[(String, Vec2, LightState)],
    stop_lines: &[StopLineEntity],
) -> fg::SceneUpdate {
    let ts = Some(timestamp(time_ns));
    let lifetime = Some(fg::Duration::new(0, 250_000_000));
    let cube = |pose: Pose2, z: f64, size: fg::Vector3, rgb: [u8; 3]| fg::CubePrimitive {
        pose: Some(fg::Pose {
            position: Some(v3(pose.position.x, pose.position.y, z)),
            orientation: Some(yaw_quaternion(pose.yaw_rad)),
        }),
        size: Some(size),
        color: Some(color(rgb)),
    };
    let mut entities = Vec::with_capacity(vehicles.len() + lamps.len() + stop_lines.len());
    for v in vehicles {
        entities.push(fg::SceneEntity {
            timestamp: ts,
            frame_id: FRAME_WORLD.into(),
            id: v.id.clone(),
            lifetime,
            frame_locked: false,
            metadata: vec![
                fg::KeyValuePair {
                    key: "kind".into(),
                    value: match v.kind {
                        ActorKind::Vehicle => "vehicle",
                        ActorKind::Pedestrian => "pedestrian",
                    }
                    .into(),
                },
                fg::KeyValuePair {
                    key: "type".into(),
                    value: v.type_id.clone(),
                },
                fg::KeyValuePair {
                    key: "speed_mps".into(),
                    value: format!("{:.3}", v.speed_mps),
                },
                fg::KeyValuePair {
                    key: "braking".into(),
                    value: if v.braking { "1" } else { "0" }.into(),
                },
            ],
            cubes: vec![cube(
                v.pose,
                v.height_m / 2.0,
                v3(v.length_m, v.width_m, v.height_m),
                vehicle_color(&v.id, palette),
            )],
            ..Default::default()
        });
    }
    for (id, position, state) in lamps {
        let rgb = light_rgb(*state);
        entities.push(fg::SceneEntity {
            timestamp: ts,
            frame_id: FRAME_WORLD.into(),
            id: id.clone(),
            lifetime,
            metadata: vec![fg::KeyValuePair {
                key: "state".into(),
                value: light_name(*state).into(),
            }],
            cubes: vec![cube(
                Pose2 {
                    position: *position,
                    yaw_rad: 0.0,
                },
                4.0,
                v3(0.4, 0.4, 1.0),
                rgb,
            )],
            ..Default::default()
        });
    }
    for line in stop_lines {
        let kv = |key: &str, value: String| fg::KeyValuePair {
            key: key.into(),
            value,
        };
        entities.push(fg::SceneEntity {
            timestamp: ts,
            frame_id: FRAME_WORLD.into(),
            id: format!("stop:{}", line.index),
            lifetime,
            metadata: vec![
                kv("kind", "stop_line".into()),
                kv("state", light_name(line.state).into()),
                kv("tls", line.tls_id.clone()),
                kv("link", line.link_index.to_string()),
                kv("lane", line.lane_id.clone()),
                kv("affects_ego", line.affects_ego.to_string()),
            ],
            cubes: vec![cube(
                Pose2 {
                    position: line.centre,
                    yaw_rad: line.heading_rad,
                },
                0.01,
                v3(STOP_LINE_ENTITY_DEPTH_M, line.lane_width_m, 0.02),
                light_rgb(line.state),
            )],
            ..Default::default()
        });
    }
    fg::SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

fn light_rgb(state: LightState) -> [u8; 3] {
    match state {
        LightState::Red => [230, 20, 20],
        LightState::Yellow | LightState::RedYellow => [240, 200, 20],
        LightState::Green => [20, 210, 60],
        LightState::Off => [40, 40, 40],
    }
}

/// The `/privileged` message of a step's privileged observation.
pub fn privileged(time_s: f64, p: &Privileged) -> mv::PrivilegedObservation {
    mv::PrivilegedObservation {
        time_s,
        light_state: p.light as u32,
        light_distance_m: p.light_distance_m,
        actors: p
            .actors
            .iter()
            .map(|a| mv::ActorToken {
                id: a.id.clone(),
                position_ego_m: Some(mv_vec2(a.position_ego_m)),
                yaw_rad: a.yaw_rad,
                speed_mps: a.speed_mps,
                length_m: a.length_m,
                width_m: a.width_m,
                kind: a.kind as u32,
                braking: a.braking,
            })
            .collect(),
        route_ego_m: p.route_ego_m.iter().map(|v| mv_vec2(*v)).collect(),
        speed_limit_mps: p.speed_limit_mps,
    }
}

pub fn light_name(state: LightState) -> &'static str {
    match state {
        LightState::Red => "red",
        LightState::RedYellow => "red_yellow",
        LightState::Yellow => "yellow",
        LightState::Green => "green",
        LightState::Off => "off",
    }
}

/// The full profile with its raw physics vector, mask and dimension names.
pub fn vehicle_physics(
    profile: &VehicleProfile,
    layout: PhysicsLayout,
) -> Result<mv::VehiclePhysics, mvdata_schemas::ProfileError> {
    let v = layout.vector(profile)?;
    let mounts = profile.sensor_mounts();
    let e = &profile.extent;
    Ok(mv::VehiclePhysics {
        id: profile.id.clone(),
        name: profile.name.clone(),
        role: profile.role.as_str().into(),
        length_m: e.length_m,
        width_m: e.width_m,
        height_m: e.height_m,
        mass_kg: profile.mass_kg,
        max_rpm: profile.max_rpm,
        torque_curve: profile
            .torque_curve
            .iter()
            .map(|t| mv::TorquePoint {
                rpm: t.rpm,
                torque_nm: t.torque_nm,
            })
            .collect(),
        final_ratio: profile.final_ratio,
        gears: profile
            .gears
            .iter()
            .map(|g| mv::Gear {
                ratio: g.ratio,
                up_ratio: g.up_ratio,
                down_ratio: g.down_ratio,
            })
            .collect(),
        gear_switch_time_s: profile.gear_switch_time_s,
        drag_coefficient: profile.drag_coefficient,
        center_of_mass_m: profile.center_of_mass_m.to_vec(),
        wheelbase_m: profile.wheelbase_m,
        track_width_m: profile.track_width_m,
        wheel_radius_m: profile.wheel_radius_m,
        tire_friction: profile.tire_friction,
        max_steer_angle_deg: profile.max_steer_angle_deg,
        steering_curve: profile
            .steering_curve
            .iter()
            .map(|s| mv::SteerPoint {
                speed_mps: s.speed_mps,
                factor: s.factor,
            })
            .collect(),
        max_brake_torque_front_nm: profile.max_brake_torque_front_nm,
        max_brake_torque_rear_nm: profile.max_brake_torque_rear_nm,
        camera_mount_m: mounts.camera_m.to_vec(),
        lidar_mount_m: mounts.lidar_m.to_vec(),
        physics_vector: v.values,
        physics_mask: v.mask.iter().map(|m| *m as u32).collect(),
        dimension_names: layout.names(),
        torque_points: layout.torque_points as u32,
        gear_slots: layout.gears as u32,
        profile_toml: mvdata_schemas::catalogue::to_toml(std::slice::from_ref(profile)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_cloud_packs_13_bytes_a_point_found_through_its_fields() {
        let points = [
            LidarPoint {
                x: 1.5,
                y: -2.25,
                z: 0.125,
                intensity: 1.0,
            },
            LidarPoint {
                x: -80.0,
                y: 3.0e-3,
                z: -1.75,
                // CARLA's intensity at 100 m: exp(-0.4).
                intensity: 0.670_32,
            },
        ];
        let cloud = point_cloud(7, &points);
        assert_eq!(cloud.point_stride, 13);
        assert_eq!(cloud.data.len(), 26);
        let offset = |name: &str| {
            let f = cloud.fields.iter().find(|f| f.name == name).unwrap();
            (f.offset as usize, f.r#type)
        };
        use fg::packed_element_field::NumericType;
        for (p, bytes) in points.iter().zip(cloud.data.chunks_exact(13)) {
            let read = |name: &str| {
                let (at, t) = offset(name);
                assert_eq!(t, NumericType::Float32 as i32, "{name}");
                f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
            };
            assert_eq!([read("x"), read("y"), read("z")], [p.x, p.y, p.z]);
            let (at, t) = offset("intensity");
            assert_eq!(t, NumericType::Uint8 as i32);
            assert!((bytes[at] as f32 / 255.0 - p.intensity).abs() <= 0.5 / 255.0);
        }
        assert_eq!(cloud.data[12], 255);
        assert_eq!(cloud.data[25], 171);
        assert_eq!((intensity_byte(-0.1), intensity_byte(1.2)), (0, 255));
    }
}
