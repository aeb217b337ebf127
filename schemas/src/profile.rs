//! The vehicle physics profile: every physical property of a vehicle that the pipeline uses,
//! in SI units (engine speed in rpm, the steer setting in degrees), and its validation.
//!
//! Frame: x forward, y left, z up. Positions on the vehicle (centre of mass, sensor mounts) are
//! relative to the centre of the bounding box for x and y, and to the box centre (centre of
//! mass) or the ground below it (sensor mounts) for z.

use serde::{Deserialize, Serialize};

/// Whether a vehicle is used for training or kept unseen for evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    Train,
    Holdout,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::Train => "train",
            Role::Holdout => "holdout",
        }
    }
}

/// Full size of the vehicle's bounding box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Extent {
    pub length_m: f64,
    pub width_m: f64,
    pub height_m: f64,
}

/// One point of the engine torque curve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TorquePoint {
    pub rpm: f64,
    pub torque_nm: f64,
}

/// One forward gear of the automatic gearbox. The shift points are fractions of max rpm;
/// an `up_ratio` of 0 means the gearbox never shifts up from this gear.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gear {
    pub ratio: f64,
    pub up_ratio: f64,
    pub down_ratio: f64,
}

/// One point of the steering curve: the fraction of the max steer angle usable at a speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteerPoint {
    pub speed_mps: f64,
    pub factor: f64,
}

/// Where the sensors sit: x, y from the box centre, z above the ground, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorMounts {
    pub camera_m: [f64; 3],
    pub lidar_m: [f64; 3],
}

/// The reference car of the TransFuser++ rig (`vehicle.lincoln.mkz_2017`): its length and
/// height, and where the rig mounts the camera and LiDAR on it.
const RIG_CAR_LENGTH_M: f64 = 4.9017;
const RIG_CAR_HEIGHT_M: f64 = 1.5107;
const RIG_CAMERA_M: [f64; 3] = [-1.5, 0.0, 2.0];
const RIG_LIDAR_M: [f64; 3] = [0.0, 0.0, 2.5];

impl SensorMounts {
    /// The default rig for a vehicle of this size: the TransFuser++ mounts of the reference car,
    /// with x scaled by the vehicle's length and the same clearance above the roof (camera
    /// 0.49 m, LiDAR 0.99 m above it), so a truck's sensors sit higher and a small car's lower.
    pub fn default_for(extent: &Extent) -> Self {
        let scale_x = extent.length_m / RIG_CAR_LENGTH_M;
        let above_roof = |z: f64| extent.height_m + (z - RIG_CAR_HEIGHT_M);
        SensorMounts {
            camera_m: [
                RIG_CAMERA_M[0] * scale_x,
                RIG_CAMERA_M[1],
                above_roof(RIG_CAMERA_M[2]),
            ],
            lidar_m: [
                RIG_LIDAR_M[0] * scale_x,
                RIG_LIDAR_M[1],
                above_roof(RIG_LIDAR_M[2]),
            ],
        }
    }
}

/// The physics of one vehicle. Field names carry their units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleProfile {
    /// Stable identifier, e.g. the CARLA blueprint `vehicle.lincoln.mkz_2017`.
    pub id: String,
    /// Human-readable name.
    pub name: String,
    /// Default role in the splits.
    pub role: Role,
    pub extent: Extent,
    pub mass_kg: f64,
    pub max_rpm: f64,
    /// Engine torque over engine speed; linear between points, constant beyond the ends.
    pub torque_curve: Vec<TorquePoint>,
    pub final_ratio: f64,
    pub gears: Vec<Gear>,
    pub gear_switch_time_s: f64,
    pub drag_coefficient: f64,
    /// Centre of mass as an offset from the centre of the bounding box (x, y, z).
    pub center_of_mass_m: [f64; 3],
    pub wheelbase_m: f64,
    pub track_width_m: f64,
    pub wheel_radius_m: f64,
    /// The simulator's tyre-friction setting (3.5 for every CARLA car): a PhysX multiplier,
    /// not a Coulomb coefficient. The dynamics model maps it to a road friction coefficient.
    pub tire_friction: f64,
    /// The simulator's front-wheel steer setting (70 degrees for CARLA cars), not the road-wheel
    /// angle; the dynamics model maps it to a realistic lock angle.
    pub max_steer_angle_deg: f64,
    /// Steer factor over speed; linear between points, constant beyond the ends.
    pub steering_curve: Vec<SteerPoint>,
    /// Max brake torque of one front wheel.
    pub max_brake_torque_front_nm: f64,
    /// Max brake torque of one rear wheel.
    pub max_brake_torque_rear_nm: f64,
    /// Sensor mounts; when absent, [`SensorMounts::default_for`] the extent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensors: Option<SensorMounts>,
}

/// One broken rule: the field (with its index path), its value and why it is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    pub field: String,
    pub value: String,
    pub reason: String,
}

impl VehicleProfile {
    /// The sensor mounts of this vehicle (explicit, or the documented default).
    pub fn sensor_mounts(&self) -> SensorMounts {
        self.sensors
            .unwrap_or_else(|| SensorMounts::default_for(&self.extent))
    }

    /// Checks every rule; returns all violations (empty when the profile is valid).
    pub fn validate(&self) -> Vec<Violation> {
        let mut v = Checker::default();
        let id_ok = !self.id.is_empty()
            && self
                .id
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
            && !self.id.starts_with('.');
        v.rule(
            id_ok,
            "id",
            format!("{:?}", self.id),
            "must be non-empty, start with no '.', and use only ASCII letters, digits, '.', '_' and '-'",
        );
        v.rule(
            !self.name.trim().is_empty(),
            "name",
            format!("{:?}", self.name),
            "must not be empty",
        );

        let e = &self.extent;
        v.positive("extent.length_m", e.length_m, 30.0);
        v.positive("extent.width_m", e.width_m, 5.0);
        v.positive("extent.height_m", e.height_m, 6.0);
        v.positive("mass_kg", self.mass_kg, 60_000.0);
        v.positive("max_rpm", self.max_rpm, 30_000.0);
        v.positive("final_ratio", self.final_ratio, 50.0);
        v.range("gear_switch_time_s", self.gear_switch_time_s, 0.0, 10.0);
        v.range("drag_coefficient", self.drag_coefficient, 0.0, 3.0);
        v.positive("wheelbase_m", self.wheelbase_m, 20.0);
        v.positive("track_width_m", self.track_width_m, 5.0);
        v.positive("wheel_radius_m", self.wheel_radius_m, 2.0);
        v.positive("tire_friction", self.tire_friction, 10.0);
        v.positive("max_steer_angle_deg", self.max_steer_angle_deg, 90.0);
        v.range(
            "max_brake_torque_front_nm",
            self.max_brake_torque_front_nm,
            0.0,
            1e6,
        );
        v.range(
            "max_brake_torque_rear_nm",
            self.max_brake_torque_rear_nm,
            0.0,
            1e6,
        );
        if self.max_brake_torque_front_nm.is_finite() && self.max_brake_torque_rear_nm.is_finite() {
            v.rule(
                self.max_brake_torque_front_nm + self.max_brake_torque_rear_nm > 0.0,
                "max_brake_torque_front_nm",
                fmt_num(self.max_brake_torque_front_nm),
                "front and rear brake torque cannot both be zero",
            );
        }
        if e.length_m.is_finite() && self.wheelbase_m.is_finite() {
            v.rule(
                self.wheelbase_m < e.length_m,
                "wheelbase_m",
                fmt_num(self.wheelbase_m),
                &format!(
                    "must be shorter than the length ({} m)",
                    fmt_num(e.length_m)
                ),
            );
        }
        if e.width_m.is_finite() && self.track_width_m.is_finite() {
            v.rule(
                self.track_width_m <= e.width_m,
                "track_width_m",
                fmt_num(self.track_width_m),
                &format!("must not exceed the width ({} m)", fmt_num(e.width_m)),
            );
        }
        if e.height_m.is_finite() && self.wheel_radius_m.is_finite() {
            v.rule(
                self.wheel_radius_m < e.height_m,
                "wheel_radius_m",
                fmt_num(self.wheel_radius_m),
                &format!("must be less than the height ({} m)", fmt_num(e.height_m)),
            );
        }
        let half = [e.length_m / 2.0, e.width_m / 2.0, e.height_m / 2.0];
        for (axis, (&c, &h)) in ["x", "y", "z"]
            .iter()
            .zip(self.center_of_mass_m.iter().zip(&half))
        {
            let field = format!("center_of_mass_m.{axis}");
            if v.finite(&field, c) && h.is_finite() {
                v.rule(
                    c.abs() <= h,
                    &field,
                    fmt_num(c),
                    &format!(
                        "the centre of mass must lie inside the body (|{axis}| <= {} m)",
                        fmt_num(h)
                    ),
                );
            }
        }

        v.rule(
            !self.torque_curve.is_empty(),
            "torque_curve",
            "[]".into(),
            "needs at least one point",
        );
        let mut prev_rpm = f64::NEG_INFINITY;
        for (i, p) in self.torque_curve.iter().enumerate() {
            let rpm_field = format!("torque_curve[{i}].rpm");
            if v.finite(&rpm_field, p.rpm) {
                v.rule(
                    p.rpm > prev_rpm,
                    &rpm_field,
                    fmt_num(p.rpm),
                    &format!(
                        "rpm must be strictly increasing (previous point: {})",
                        fmt_num(prev_rpm)
                    ),
                );
                prev_rpm = p.rpm;
            }
            v.range(
                &format!("torque_curve[{i}].torque_nm"),
                p.torque_nm,
                0.0,
                1e5,
            );
        }
        if !self.torque_curve.is_empty()
            && self.torque_curve.iter().all(|p| p.torque_nm.is_finite())
        {
            v.rule(
                self.torque_curve.iter().any(|p| p.torque_nm > 0.0),
                "torque_curve",
                "all zero".into(),
                "needs at least one point with positive torque",
            );
        }

        v.rule(
            !self.gears.is_empty(),
            "gears",
            "[]".into(),
            "needs at least one forward gear",
        );
        for (i, g) in self.gears.iter().enumerate() {
            v.positive(&format!("gears[{i}].ratio"), g.ratio, 50.0);
            v.range(&format!("gears[{i}].up_ratio"), g.up_ratio, 0.0, 1.0);
            v.range(&format!("gears[{i}].down_ratio"), g.down_ratio, 0.0, 1.0);
        }

        v.rule(
            !self.steering_curve.is_empty(),
            "steering_curve",
            "[]".into(),
            "needs at least one point",
        );
        let mut prev_speed = f64::NEG_INFINITY;
        for (i, p) in self.steering_curve.iter().enumerate() {
            let field = format!("steering_curve[{i}].speed_mps");
            if v.finite(&field, p.speed_mps) {
                v.rule(
                    p.speed_mps >= 0.0,
                    &field,
                    fmt_num(p.speed_mps),
                    "must not be negative",
                );
                v.rule(
                    p.speed_mps > prev_speed,
                    &field,
                    fmt_num(p.speed_mps),
                    "speeds must be strictly increasing",
                );
                prev_speed = p.speed_mps;
            }
            v.positive(&format!("steering_curve[{i}].factor"), p.factor, 1.0);
        }

        if let Some(s) = &self.sensors {
            for (name, mount) in [("camera_m", s.camera_m), ("lidar_m", s.lidar_m)] {
                for (axis, c) in ["x", "y", "z"].iter().zip(mount) {
                    v.range(&format!("sensors.{name}.{axis}"), c, -50.0, 50.0);
                }
            }
        }
        v.violations
    }
}

/// Formats a number for an error message (shows `NaN` and `inf` as such).
fn fmt_num(x: f64) -> String {
    format!("{x}")
}

#[derive(Default)]
struct Checker {
    violations: Vec<Violation>,
}

impl Checker {
    fn rule(&mut self, ok: bool, field: &str, value: String, reason: &str) {
        if !ok {
            self.violations.push(Violation {
                field: field.to_owned(),
                value,
                reason: reason.to_owned(),
            });
        }
    }

    /// Records a violation for a non-finite number; returns whether it was finite.
    fn finite(&mut self, field: &str, x: f64) -> bool {
        self.rule(x.is_finite(), field, fmt_num(x), "must be a finite number");
        x.is_finite()
    }

    /// `0 < x <= max`.
    fn positive(&mut self, field: &str, x: f64, max: f64) {
        if self.finite(field, x) {
            self.rule(x > 0.0, field, fmt_num(x), "must be positive");
            self.rule(
                x <= max,
                field,
                fmt_num(x),
                &format!("must be at most {max}"),
            );
        }
    }

    /// `min <= x <= max`.
    fn range(&mut self, field: &str, x: f64, min: f64, max: f64) {
        if self.finite(field, x) {
            self.rule(
                (min..=max).contains(&x),
                field,
                fmt_num(x),
                &format!("must be between {min} and {max}"),
            );
        }
    }
}
