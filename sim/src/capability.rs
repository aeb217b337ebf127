//! What a vehicle can do, from its profile alone, before any controller: the figures the expert
//! plans with (how hard it may brake, accelerate and corner, how tight it can turn) and the
//! predictions the physics-signature report ranks the measured motion against.
//!
//! Model choices (docs/dynamics.md):
//! - Centre-of-mass height = half the body height plus CARLA's centre-of-mass z offset (CARLA
//!   offsets PhysX's default centre of mass, the middle of the box), at least 0.2 m.
//! - Lateral limit: the tyre limit with lateral load transfer and tyre load sensitivity
//!   (a = mu g (1 - k x²), x = 2 h a / (t g)), or the static rollover limit g t / (2 h) if lower.

use serde::Serialize;

use mvdata_schemas::VehicleProfile;
use mvdata_schemas::performance::{DRIVETRAIN_EFFICIENCY, GRAVITY_MPS2};

use crate::controller::THROTTLE_CAP;
use crate::dynamics::{Control, LOAD_SENSITIVITY, Vehicle, VehicleParams, com_height_m};

/// What a profile predicts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Capability {
    /// Peak engine torque through first gear and the final ratio at the wheel radius, over the
    /// mass, capped at 1 g, m/s².
    pub launch_mps2: f64,
    /// The best 1 s mean acceleration of a launch from rest at the controller's throttle cap on
    /// flat ground, over seconds that begin below `LAUNCH_BELOW_MPS`, by the dynamics model
    /// (torque curve, gears and their switch time, tyres, resistances), m/s².
    pub launch_at_cap_mps2: f64,
    /// The brakes' wheel force over the mass (before the tyres), m/s².
    pub brake_mps2: f64,
    /// The strongest deceleration brakes and tyres allow on flat ground, m/s².
    pub max_decel_mps2: f64,
    /// The tyre limit mu g, m/s².
    pub tyre_limit_mps2: f64,
    /// The lateral-acceleration limit (tyres with load transfer, or rollover), m/s².
    pub lateral_mps2: f64,
    /// Height of the centre of mass above the ground, m.
    pub com_height_m: f64,
    /// Smallest turning radius of the rear axle at low speed, m.
    pub min_turn_radius_m: f64,
    pub power_to_mass_w_per_kg: f64,
}

/// The lateral limit a = mu g (1 - k x²) with x = 2 h a / (t g), solved by fixed point,
/// or the rollover limit if lower, m/s².
pub fn lateral_limit_mps2(mu: f64, com_height_m: f64, track_width_m: f64) -> f64 {
    let ratio = 2.0 * com_height_m / track_width_m.max(0.1);
    let mut a = mu * GRAVITY_MPS2;
    for _ in 0..20 {
        let x = ratio * a / GRAVITY_MPS2;
        a = mu * GRAVITY_MPS2 * (1.0 - LOAD_SENSITIVITY * x * x).max(0.2);
    }
    let rollover = GRAVITY_MPS2 / ratio.max(1e-3);
    a.min(rollover)
}

/// Launches are measured below this speed, m/s.
pub const LAUNCH_BELOW_MPS: f64 = 8.0;
/// Steps of the 1 s windows of mean acceleration (20 Hz).
pub const WINDOW_STEPS: usize = 20;
const STEP_S: f64 = 0.05;

/// The best 1 s mean acceleration from rest at the throttle cap over windows that begin below
/// `LAUNCH_BELOW_MPS` (as `signature.rs` measures launches), m/s².
fn open_loop_launch_mps2(profile: &VehicleProfile) -> f64 {
    let mut vehicle = Vehicle::new(profile, crate::geometry::Vec2::new(0.0, 0.0), 0.0);
    let control = Control {
        throttle: THROTTLE_CAP,
        steer: 0.0,
        brake: 0.0,
    };
    let mut speeds = vec![0.0];
    let mut above = 0;
    // On until a full window has passed above the launch speed (or 30 s).
    for _ in 0..(30.0 / STEP_S) as usize {
        vehicle.step(control, STEP_S);
        let v = vehicle.state().speed_mps();
        speeds.push(v);
        above = if v >= LAUNCH_BELOW_MPS { above + 1 } else { 0 };
        if above >= WINDOW_STEPS {
            break;
        }
    }
    speeds
        .windows(WINDOW_STEPS + 1)
        .filter(|w| w[0] < LAUNCH_BELOW_MPS)
        .map(|w| (w[WINDOW_STEPS] - w[0]) / (WINDOW_STEPS as f64 * STEP_S))
        .fold(0.0, f64::max)
}

impl Capability {
    pub fn of(profile: &VehicleProfile) -> Capability {
        let params = VehicleParams::from_profile(profile);
        let mass = profile.mass_kg;
        let peak_torque_nm = profile
            .torque_curve
            .iter()
            .map(|t| t.torque_nm)
            .fold(0.0, f64::max);
        let first_gear = profile.gears.first().map_or(0.0, |g| g.ratio);
        let launch_force_n =
            peak_torque_nm * first_gear * profile.final_ratio * DRIVETRAIN_EFFICIENCY
                / profile.wheel_radius_m;
        let tyre_limit = params.mu * GRAVITY_MPS2;
        let com_height = com_height_m(profile);
        Capability {
            launch_mps2: (launch_force_n / mass).min(GRAVITY_MPS2),
            launch_at_cap_mps2: open_loop_launch_mps2(profile),
            brake_mps2: params.max_brake_force_n / mass,
            max_decel_mps2: params.max_brake_decel_mps2(),
            tyre_limit_mps2: tyre_limit,
            lateral_mps2: lateral_limit_mps2(params.mu, com_height, profile.track_width_m),
            com_height_m: com_height,
            min_turn_radius_m: params.wheelbase_m / params.max_road_wheel_angle_rad.tan(),
            power_to_mass_w_per_kg: profile.power_to_mass_w_per_kg(),
        }
    }

    /// The forward acceleration the fixed controller's throttle cap gives at a speed, in the
    /// best gear within max rpm and within the tyres, after drag and rolling resistance, m/s².
    pub fn accel_at(&self, profile: &VehicleProfile, speed_mps: f64) -> f64 {
        let drive = (THROTTLE_CAP * profile.max_drive_force_n(speed_mps.max(0.5)))
            .min(self.tyre_limit_mps2 * profile.mass_kg);
        (drive - profile.resistance_n(speed_mps.max(0.0))) / profile.mass_kg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn get(id: &str) -> &'static VehicleProfile {
        mvdata_schemas::catalogue_vehicle(id).unwrap()
    }

    #[test]
    fn capability_follows_the_profile() {
        let fire = Capability::of(get("vehicle.carlamotors.firetruck"));
        let mkz = Capability::of(get("vehicle.lincoln.mkz_2017"));
        assert!(
            fire.brake_mps2 < 2.0 && mkz.brake_mps2 > 8.0,
            "{fire:?} {mkz:?}"
        );
        assert!(fire.max_decel_mps2 <= fire.brake_mps2);
        assert!(mkz.max_decel_mps2 <= mkz.tyre_limit_mps2);
        assert!(fire.launch_mps2 < mkz.launch_mps2);
        assert!(fire.power_to_mass_w_per_kg < mkz.power_to_mass_w_per_kg);
        assert!(mkz.launch_mps2 <= GRAVITY_MPS2);
        // At the throttle cap the launch is within the first-gear bound; the Prius (2 m/s² of
        // first-gear drive force) launches far slower than the MKZ.
        for c in [fire, mkz] {
            assert!(
                c.launch_at_cap_mps2 > 0.5 && c.launch_at_cap_mps2 <= c.launch_mps2,
                "{c:?}"
            );
        }
        let prius = Capability::of(get("vehicle.toyota.prius"));
        assert!(
            prius.launch_at_cap_mps2 < 0.5 * mkz.launch_at_cap_mps2,
            "{prius:?}"
        );
        // The MKZ: half of 1.51 m minus CARLA's 0.3 m offset.
        assert!((mkz.com_height_m - 0.455).abs() < 0.01, "{mkz:?}");
        // The firetruck's 5 m wheelbase turns wider than the MKZ's 2.9 m.
        assert!(fire.min_turn_radius_m > 1.6 * mkz.min_turn_radius_m);
        // At 10 m/s the MKZ out-accelerates the firetruck by far.
        let (a_mkz, a_fire) = (
            mkz.accel_at(get("vehicle.lincoln.mkz_2017"), 10.0),
            fire.accel_at(get("vehicle.carlamotors.firetruck"), 10.0),
        );
        assert!(a_mkz > 3.0 * a_fire && a_fire > 0.0, "{a_mkz} {a_fire}");
    }

    /// A vehicle that passes the launch speed within a second (the Mini Cooper S 2021 with three
    /// times its torque, like sampled vehicles) launches at its tyres' limit, not at 0.
    #[test]
    fn a_launch_shorter_than_a_window_is_measured() {
        let mut strong = get("vehicle.mini.cooper_s_2021").clone();
        for t in &mut strong.torque_curve {
            t.torque_nm *= 3.0;
        }
        let c = Capability::of(&strong);
        assert!(
            c.launch_at_cap_mps2 > 0.7 * c.tyre_limit_mps2
                && c.launch_at_cap_mps2 <= c.tyre_limit_mps2 + 0.1,
            "{c:?}"
        );
    }

    #[test]
    fn a_higher_centre_of_mass_lowers_the_lateral_limit() {
        let mu = 0.9;
        let low = lateral_limit_mps2(mu, 0.4, 1.6);
        let high = lateral_limit_mps2(mu, 0.8, 1.6);
        assert!(low < mu * GRAVITY_MPS2 && high < low, "{low} {high}");
        // A narrow, tall body tips before it slides: the rollover limit g t / 2h.
        let tall = lateral_limit_mps2(mu, 1.5, 1.6);
        assert!((tall - GRAVITY_MPS2 * 1.6 / 3.0).abs() < 1e-9, "{tall}");
    }
}
