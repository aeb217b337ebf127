//! Quasi-static performance figures derived from a profile: torque and steer-curve lookups,
//! peak power, and whether the drivetrain can hold a speed against drag and rolling resistance.
//! The dynamics model in `collector` uses the same lookups and constants.

use crate::profile::VehicleProfile;

/// Standard gravity, m/s².
pub const GRAVITY_MPS2: f64 = 9.81;
/// Air density at sea level and 15 °C, kg/m³.
pub const AIR_DENSITY_KG_M3: f64 = 1.225;
/// Rolling-resistance coefficient of a car tyre on asphalt.
pub const ROLLING_RESISTANCE: f64 = 0.015;
/// Share of engine torque that reaches the wheels.
pub const DRIVETRAIN_EFFICIENCY: f64 = 0.9;

const RAD_PER_S_PER_RPM: f64 = std::f64::consts::TAU / 60.0;

/// Piecewise-linear lookup over sorted `(x, y)` points, constant beyond the ends.
pub fn interpolate(points: impl Iterator<Item = (f64, f64)> + Clone, x: f64) -> f64 {
    let mut prev: Option<(f64, f64)> = None;
    for (px, py) in points.clone() {
        match prev {
            None if x <= px => return py,
            Some((x0, y0)) if x <= px => {
                let t = if px > x0 { (x - x0) / (px - x0) } else { 1.0 };
                return y0 + t * (py - y0);
            }
            _ => prev = Some((px, py)),
        }
    }
    prev.map_or(0.0, |(_, y)| y)
}

impl VehicleProfile {
    /// Engine torque at an engine speed, N m.
    ///
    /// Linear between the tabulated points and the first point's torque below them. Beyond
    /// the last point the engine holds that point's power (torque falls as 1/rpm) up to max
    /// rpm, as an electric motor's constant-power region does. PhysX instead clamps the torque
    /// to the last value, which turns e.g. the Microlino's 215 N m at 1534 rpm into 180 kW at
    /// 8000 rpm; holding power keeps the peak powers of `shared/guides/physics-notes.md`
    /// (35 kW for the Microlino, 251 kW for the Model 3) and still lets max rpm bound the
    /// top speed.
    pub fn torque_at_rpm(&self, rpm: f64) -> f64 {
        match self.torque_curve.last() {
            Some(last) if rpm > last.rpm && last.rpm > 0.0 => last.torque_nm * last.rpm / rpm,
            _ => interpolate(self.torque_curve.iter().map(|p| (p.rpm, p.torque_nm)), rpm),
        }
    }

    /// The steering-curve factor at a speed (1.0 means the full steer angle is available).
    pub fn steer_factor_at(&self, speed_mps: f64) -> f64 {
        interpolate(
            self.steering_curve.iter().map(|p| (p.speed_mps, p.factor)),
            speed_mps,
        )
    }

    /// Frontal area used for aerodynamic drag, m² (width x height of the box).
    pub fn frontal_area_m2(&self) -> f64 {
        self.extent.width_m * self.extent.height_m
    }

    /// Engine speed for a wheel speed in a gear, rpm.
    pub fn engine_rpm(&self, speed_mps: f64, gear_ratio: f64) -> f64 {
        speed_mps / self.wheel_radius_m * gear_ratio * self.final_ratio / RAD_PER_S_PER_RPM
    }

    /// Peak engine power between 0 and max rpm, W.
    pub fn peak_power_w(&self) -> f64 {
        const STEPS: usize = 400;
        (0..=STEPS)
            .map(|i| {
                let rpm = self.max_rpm * i as f64 / STEPS as f64;
                self.torque_at_rpm(rpm) * rpm * RAD_PER_S_PER_RPM
            })
            .fold(0.0, f64::max)
    }

    /// Peak power per kilogram, W/kg.
    pub fn power_to_mass_w_per_kg(&self) -> f64 {
        self.peak_power_w() / self.mass_kg
    }

    /// The brakes' total force at the road (two wheels per axle, each with its axle's brake
    /// torque), N.
    pub fn max_brake_force_n(&self) -> f64 {
        2.0 * (self.max_brake_torque_front_nm + self.max_brake_torque_rear_nm) / self.wheel_radius_m
    }

    /// Drag plus rolling resistance at a speed on flat ground, N.
    pub fn resistance_n(&self, speed_mps: f64) -> f64 {
        0.5 * AIR_DENSITY_KG_M3
            * self.drag_coefficient
            * self.frontal_area_m2()
            * speed_mps
            * speed_mps
            + ROLLING_RESISTANCE * self.mass_kg * GRAVITY_MPS2
    }

    /// Largest wheel force the drivetrain gives at a speed in any gear within max rpm, N.
    pub fn max_drive_force_n(&self, speed_mps: f64) -> f64 {
        self.gears
            .iter()
            .filter_map(|g| {
                let rpm = self.engine_rpm(speed_mps, g.ratio);
                (rpm <= self.max_rpm).then(|| {
                    self.torque_at_rpm(rpm) * g.ratio * self.final_ratio * DRIVETRAIN_EFFICIENCY
                        / self.wheel_radius_m
                })
            })
            .fold(0.0, f64::max)
    }

    /// Whether the vehicle can hold this speed on flat ground (some gear within max rpm gives
    /// more force than drag and rolling resistance take).
    pub fn can_hold_speed(&self, speed_mps: f64) -> bool {
        self.max_drive_force_n(speed_mps) > self.resistance_n(speed_mps)
    }
}

#[cfg(test)]
mod tests {
    use super::interpolate;

    #[test]
    fn interpolation_is_linear_inside_and_constant_outside() {
        let pts = [(0.0, 400.0), (3000.0, 540.0), (6000.0, 300.0)];
        let f = |x| interpolate(pts.iter().copied(), x);
        assert_eq!(f(-5.0), 400.0);
        assert_eq!(f(0.0), 400.0);
        assert_eq!(f(1500.0), 470.0);
        assert_eq!(f(4500.0), 420.0);
        assert_eq!(f(9000.0), 300.0);
        assert_eq!(interpolate([(1.0, 2.0)].into_iter(), 5.0), 2.0);
    }
}
