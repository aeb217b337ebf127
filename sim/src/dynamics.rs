//! Ego vehicle dynamics parameterised only by the `VehicleProfile`: an engine on its torque
//! curve through an automatic gearbox, drag, rolling resistance and brakes, all limited by
//! tyre friction, and a single-track (bicycle) model that is kinematic at low speed and has
//! saturating linear tyres at speed. Integrated in sub-steps of the 20 Hz simulation step.
//!
//! Model choices (see docs/dynamics.md for the reasoning):
//! - Road friction mu = 0.9 x tire_friction / 3.5: CARLA's PhysX multiplier 3.5 is dry asphalt.
//! - Road-wheel lock angle = half the CARLA steer setting (70 deg -> 35 deg), at most 45 deg,
//!   scaled by the steering curve at the current speed; road-wheel steering rate 0.7 rad/s.
//! - Axles sit symmetrically about the box centre; the centre-of-mass x offset splits the load.
//! - Below the engine's idle speed the clutch slips: torque is taken at idle rpm.
//! - A gear change cuts drive for the profile's gear switch time.
//! - Centre-of-mass height = half the body height + CARLA's z offset: braking and driving move
//!   load between the axles, cornering between the sides, and the tyres' load sensitivity makes
//!   a loaded side give less grip per newton (so a taller, narrower vehicle corners slower).

use serde::{Deserialize, Serialize};

use crate::geometry::Vec2;
use mvdata_schemas::VehicleProfile;
use mvdata_schemas::performance::{
    AIR_DENSITY_KG_M3, DRIVETRAIN_EFFICIENCY, GRAVITY_MPS2, ROLLING_RESISTANCE,
};

/// Integration sub-step, s (10 per 0.05 s simulation step).
pub const SUBSTEP_S: f64 = 0.005;
/// CARLA's tyre-friction setting that corresponds to dry asphalt.
const CARLA_DRY_TIRE_FRICTION: f64 = 3.5;
const DRY_ASPHALT_MU: f64 = 0.9;
/// Road-wheel angle per unit of CARLA's steer setting (70 deg -> 35 deg).
const ROAD_WHEEL_PER_STEER_SETTING: f64 = 0.5;
const MAX_ROAD_WHEEL_ANGLE_RAD: f64 = 45.0 * std::f64::consts::PI / 180.0;
/// How fast the road wheels turn, rad/s.
pub const STEER_RATE_RAD_PER_S: f64 = 0.7;
const IDLE_RPM: f64 = 800.0;
/// Cornering stiffness per newton of axle load, 1/rad.
const CORNERING_STIFFNESS_PER_N: f64 = 15.0;
/// Speeds between which the lateral model blends from kinematic to dynamic, m/s.
const KINEMATIC_BELOW_MPS: f64 = 3.0;
const DYNAMIC_ABOVE_MPS: f64 = 6.0;
/// A downshift waits this long after an upshift (no hunting between gears), s.
const SHIFT_HOLD_S: f64 = 1.0;
/// Tyre load sensitivity k: an axle whose sides carry (1 +- x) of their static load gives
/// (1 - k x²) of its static grip.
pub const LOAD_SENSITIVITY: f64 = 0.25;
/// The centre of mass is at least this high above the ground, m.
const MIN_COM_HEIGHT_M: f64 = 0.2;

/// Height of the centre of mass above the ground: CARLA offsets PhysX's default centre of mass
/// (the middle of the box, half the height up) by the profile's z, m.
pub fn com_height_m(p: &VehicleProfile) -> f64 {
    (p.extent.height_m / 2.0 + p.center_of_mass_m[2]).max(MIN_COM_HEIGHT_M)
}

/// Driver inputs, as CARLA's VehicleControl: throttle [0, 1], steer [-1, 1] (positive left),
/// brake [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Control {
    pub throttle: f64,
    pub steer: f64,
    pub brake: f64,
}

impl Control {
    fn clamped(self) -> Control {
        let unit = |x: f64| {
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            }
        };
        Control {
            throttle: unit(self.throttle),
            steer: if self.steer.is_finite() {
                self.steer.clamp(-1.0, 1.0)
            } else {
                0.0
            },
            brake: unit(self.brake),
        }
    }
}

/// The state of the ego vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    /// Box centre in the world (network) frame, m.
    pub position_m: Vec2,
    /// Heading, radians counter-clockwise from +x.
    pub yaw_rad: f64,
    /// Velocity of the centre of mass in the body frame (x forward, y left), m/s.
    pub velocity_body_mps: Vec2,
    pub yaw_rate_rad_per_s: f64,
    /// Acceleration of the centre of mass in the body frame over the last step, m/s².
    pub accel_body_mps2: Vec2,
    /// Road-wheel angle of the front axle, rad.
    pub steer_angle_rad: f64,
    /// Current forward gear, 1-based.
    pub gear: usize,
    pub engine_rpm: f64,
}

impl VehicleState {
    /// Forward speed, m/s.
    pub fn speed_mps(&self) -> f64 {
        self.velocity_body_mps.x
    }
}

/// Physical parameters derived once from a profile.
#[derive(Debug, Clone)]
pub struct VehicleParams {
    pub mass_kg: f64,
    pub wheelbase_m: f64,
    /// Distance from the centre of mass to the front / rear axle, m.
    pub cg_to_front_m: f64,
    pub cg_to_rear_m: f64,
    pub yaw_inertia_kg_m2: f64,
    pub mu: f64,
    pub max_road_wheel_angle_rad: f64,
    pub wheel_radius_m: f64,
    /// Centre of mass offset from the box centre, body frame, m.
    pub cg_offset_m: Vec2,
    /// Four wheels at max brake torque as a force at the road, N.
    pub max_brake_force_n: f64,
    pub com_height_m: f64,
    pub track_width_m: f64,
}

impl VehicleParams {
    pub fn from_profile(p: &VehicleProfile) -> VehicleParams {
        let wheelbase = p.wheelbase_m;
        let cg_x = p.center_of_mass_m[0].clamp(-0.4 * wheelbase, 0.4 * wheelbase);
        let a = wheelbase / 2.0 - cg_x;
        let b = wheelbase / 2.0 + cg_x;
        VehicleParams {
            mass_kg: p.mass_kg,
            wheelbase_m: wheelbase,
            cg_to_front_m: a,
            cg_to_rear_m: b,
            yaw_inertia_kg_m2: p.mass_kg * a * b,
            mu: DRY_ASPHALT_MU * p.tire_friction / CARLA_DRY_TIRE_FRICTION,
            max_road_wheel_angle_rad: (p.max_steer_angle_deg.to_radians()
                * ROAD_WHEEL_PER_STEER_SETTING)
                .min(MAX_ROAD_WHEEL_ANGLE_RAD),
            wheel_radius_m: p.wheel_radius_m,
            cg_offset_m: Vec2::new(cg_x, p.center_of_mass_m[1]),
            max_brake_force_n: p.max_brake_force_n(),
            com_height_m: com_height_m(p),
            track_width_m: p.track_width_m,
        }
    }

    /// The strongest deceleration the brakes and tyres allow on flat ground, m/s².
    pub fn max_brake_decel_mps2(&self) -> f64 {
        (self.max_brake_force_n / self.mass_kg).min(self.mu * GRAVITY_MPS2)
    }
}

/// The simulated ego vehicle.
#[derive(Debug, Clone)]
pub struct Vehicle {
    profile: VehicleProfile,
    pub params: VehicleParams,
    /// Centre-of-mass position, world frame.
    cg: Vec2,
    yaw: f64,
    vx: f64,
    vy: f64,
    yaw_rate: f64,
    steer_angle: f64,
    gear_index: usize,
    shift_remaining_s: f64,
    since_upshift_s: f64,
    engine_rpm: f64,
    accel_body: Vec2,
}

impl Vehicle {
    /// A vehicle at rest at a box-centre pose, in first gear.
    pub fn new(profile: &VehicleProfile, position_m: Vec2, yaw_rad: f64) -> Vehicle {
        let params = VehicleParams::from_profile(profile);
        let cg = position_m + params.cg_offset_m.rotated(yaw_rad);
        Vehicle {
            profile: profile.clone(),
            params,
            cg,
            yaw: yaw_rad,
            vx: 0.0,
            vy: 0.0,
            yaw_rate: 0.0,
            steer_angle: 0.0,
            gear_index: 0,
            shift_remaining_s: 0.0,
            since_upshift_s: SHIFT_HOLD_S,
            engine_rpm: IDLE_RPM,
            accel_body: Vec2::new(0.0, 0.0),
        }
    }

    /// Sets the forward speed (for tests and scripted starts); the gear follows.
    pub fn set_speed(&mut self, speed_mps: f64) {
        self.vx = speed_mps.max(0.0);
        self.vy = 0.0;
        self.yaw_rate = 0.0;
        while self.gear_index + 1 < self.profile.gears.len()
            && self.wheel_rpm(self.gear_index) > self.upshift_rpm(self.gear_index)
        {
            self.gear_index += 1;
        }
        self.engine_rpm = self.wheel_rpm(self.gear_index).max(IDLE_RPM);
    }

    /// The largest road-wheel angle available at a speed, rad.
    pub fn max_steer_angle_at(&self, speed_mps: f64) -> f64 {
        self.params.max_road_wheel_angle_rad * self.profile.steer_factor_at(speed_mps.abs())
    }

    /// Current state (box-centre pose).
    pub fn state(&self) -> VehicleState {
        let centre = self.cg - self.params.cg_offset_m.rotated(self.yaw);
        VehicleState {
            position_m: centre,
            yaw_rad: self.yaw,
            velocity_body_mps: Vec2::new(self.vx, self.vy),
            yaw_rate_rad_per_s: self.yaw_rate,
            accel_body_mps2: self.accel_body,
            steer_angle_rad: self.steer_angle,
            gear: self.gear_index + 1,
            engine_rpm: self.engine_rpm,
        }
    }

    fn wheel_rpm(&self, gear_index: usize) -> f64 {
        self.profile
            .engine_rpm(self.vx.max(0.0), self.profile.gears[gear_index].ratio)
    }

    fn upshift_rpm(&self, gear_index: usize) -> f64 {
        let up = self.profile.gears[gear_index].up_ratio;
        if up > 0.0 {
            up * self.profile.max_rpm
        } else {
            f64::INFINITY
        }
    }

    /// The automatic gearbox: shifts at the profile's up/down rpm ratios.
    fn shift(&mut self, dt: f64) {
        self.since_upshift_s += dt;
        if self.shift_remaining_s > 0.0 {
            self.shift_remaining_s = (self.shift_remaining_s - dt).max(0.0);
            return;
        }
        let gears = &self.profile.gears;
        let rpm = self.wheel_rpm(self.gear_index);
        let down_rpm = gears[self.gear_index].down_ratio * self.profile.max_rpm;
        if self.gear_index + 1 < gears.len() && rpm > self.upshift_rpm(self.gear_index) {
            self.gear_index += 1;
            self.shift_remaining_s = self.profile.gear_switch_time_s;
            self.since_upshift_s = 0.0;
        } else if self.gear_index > 0 && rpm < down_rpm && self.since_upshift_s >= SHIFT_HOLD_S {
            // Only when the lower gear stays below its own up-shift point.
            let lower = self.gear_index - 1;
            if self.wheel_rpm(lower) < self.upshift_rpm(lower) {
                self.gear_index = lower;
                self.shift_remaining_s = self.profile.gear_switch_time_s;
            }
        }
    }

    /// Longitudinal wheel force from the engine, N (zero while shifting or above max rpm).
    fn drive_force(&mut self, throttle: f64) -> f64 {
        let ratio = self.profile.gears[self.gear_index].ratio * self.profile.final_ratio;
        let wheel_rpm = self.wheel_rpm(self.gear_index);
        self.engine_rpm = wheel_rpm.max(IDLE_RPM).min(self.profile.max_rpm);
        if self.shift_remaining_s > 0.0 || wheel_rpm >= self.profile.max_rpm || throttle <= 0.0 {
            return 0.0;
        }
        throttle * self.profile.torque_at_rpm(self.engine_rpm) * ratio * DRIVETRAIN_EFFICIENCY
            / self.params.wheel_radius_m
    }

    /// Advances by `dt_s` (split into sub-steps) under a control.
    pub fn step(&mut self, control: Control, dt_s: f64) {
        let control = control.clamped();
        let substeps = (dt_s / SUBSTEP_S).ceil().max(1.0) as usize;
        let dt = dt_s / substeps as f64;
        let (vx0, vy0) = (self.vx, self.vy);
        for _ in 0..substeps {
            self.substep(control, dt);
        }
        self.accel_body = Vec2::new((self.vx - vx0) / dt_s, (self.vy - vy0) / dt_s);
    }

    fn substep(&mut self, control: Control, dt: f64) {
        let p = &self.params;
        let (m, a, b, l) = (p.mass_kg, p.cg_to_front_m, p.cg_to_rear_m, p.wheelbase_m);
        let (mu, yaw_inertia) = (p.mu, p.yaw_inertia_kg_m2);
        let (h, track) = (p.com_height_m, p.track_width_m);

        // Steering: toward the commanded angle at the steering rate.
        let target = control.steer * self.max_steer_angle_at(self.vx);
        let max_change = STEER_RATE_RAD_PER_S * dt;
        self.steer_angle += (target - self.steer_angle).clamp(-max_change, max_change);
        let delta = self.steer_angle;

        // Longitudinal forces: drive and brakes limited by friction, then resistances.
        self.shift(dt);
        let friction_limit = mu * m * GRAVITY_MPS2;
        let drive = self.drive_force(control.throttle).min(friction_limit);
        let brake = (control.brake * self.params.max_brake_force_n).min(friction_limit);
        let moving = self.vx > 1e-3;
        let drag = 0.5
            * AIR_DENSITY_KG_M3
            * self.profile.drag_coefficient
            * self.profile.frontal_area_m2()
            * self.vx
            * self.vx;
        let rolling = if moving {
            ROLLING_RESISTANCE * m * GRAVITY_MPS2
        } else {
            0.0
        };
        let resist = brake + drag + rolling;
        // Brakes and resistances stop the car; they never push it backwards.
        let ax_long = if moving || drive > resist {
            (drive - resist) / m
        } else {
            0.0
        };

        // Lateral: kinematic single track ...
        let beta = (b / l * delta.tan()).atan();
        let vx_new = (self.vx + ax_long * dt).max(0.0);
        let kin_vy = vx_new * beta.tan();
        let kin_r = vx_new * delta.tan() / l;

        // ... and dynamic single track with saturating linear tyres.
        let (mut dyn_vx, mut dyn_vy, mut dyn_r) = (vx_new, kin_vy, kin_r);
        if self.vx > KINEMATIC_BELOW_MPS {
            // Longitudinal load transfer: braking loads the front axle, driving the rear.
            let transfer = m * ax_long * h / l;
            let fz_front = (m * GRAVITY_MPS2 * b / l - transfer).max(0.05 * m * GRAVITY_MPS2);
            let fz_rear = (m * GRAVITY_MPS2 * a / l + transfer).max(0.05 * m * GRAVITY_MPS2);
            // Lateral load transfer: the outer side carries (1 + x), the inner (1 - x), and
            // the load-sensitive tyres give (1 - k x²) of the axle's grip.
            let lateral_accel = (self.vx * self.yaw_rate).abs();
            let x = (2.0 * h * lateral_accel / (track.max(0.1) * GRAVITY_MPS2)).min(1.0);
            let side_factor = 1.0 - LOAD_SENSITIVITY * x * x;
            // The friction circle: longitudinal force leaves less for cornering.
            let long_use = (m * ax_long.abs() / friction_limit).min(0.95);
            let lateral_share = (1.0 - long_use * long_use).sqrt() * side_factor;
            let alpha_f = delta - (self.vy + a * self.yaw_rate).atan2(self.vx);
            let alpha_r = -(self.vy - b * self.yaw_rate).atan2(self.vx);
            let fy_f = (CORNERING_STIFFNESS_PER_N * fz_front * alpha_f).clamp(
                -mu * fz_front * lateral_share,
                mu * fz_front * lateral_share,
            );
            let fy_r = (CORNERING_STIFFNESS_PER_N * fz_rear * alpha_r)
                .clamp(-mu * fz_rear * lateral_share, mu * fz_rear * lateral_share);
            dyn_vx = (self.vx + (ax_long - fy_f * delta.sin() / m + self.vy * self.yaw_rate) * dt)
                .max(0.0);
            dyn_vy = self.vy + ((fy_f * delta.cos() + fy_r) / m - self.vx * self.yaw_rate) * dt;
            dyn_r = self.yaw_rate + (a * fy_f * delta.cos() - b * fy_r) / yaw_inertia * dt;
        }
        let t = ((self.vx - KINEMATIC_BELOW_MPS) / (DYNAMIC_ABOVE_MPS - KINEMATIC_BELOW_MPS))
            .clamp(0.0, 1.0);
        let w = t * t * (3.0 - 2.0 * t);
        self.vx = w * dyn_vx + (1.0 - w) * vx_new;
        self.vy = w * dyn_vy + (1.0 - w) * kin_vy;
        self.yaw_rate = w * dyn_r + (1.0 - w) * kin_r;

        // Pose.
        let velocity_world = Vec2::new(self.vx, self.vy).rotated(self.yaw);
        self.cg = self.cg + velocity_world * dt;
        self.yaw = crate::geometry::wrap_angle(self.yaw + self.yaw_rate * dt);
    }
}
