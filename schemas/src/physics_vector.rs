//! The flat vehicle physics vector of the MVAdapt paper: its layout (order, length, stable
//! dimension names) and the raw vector with its padding mask for one profile.
//!
//! Order: extent (3), torque curve (2 x N_torque: rpm, Nm), max rpm, mass, centre of mass (3),
//! wheelbase, wheel radius, forward gears (3 x N_gears: ratio, up ratio, down ratio). Missing
//! torque points and gears are zero-padded and masked 0. Normalisation happens in `mvprep`.
//!
//! The optional extended layout appends, after the paper's dimensions, the properties outside
//! the paper's vector that change motion: final ratio, drag coefficient, front and rear brake
//! torque, steer setting, gear switch time, track width and tyre friction.

use serde::{Deserialize, Serialize};

use crate::error::{ProfileError, Result};
use crate::profile::VehicleProfile;

/// How many torque points and gears the vector holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PhysicsLayout {
    pub torque_points: usize,
    pub gears: usize,
    /// Append the `EXTENDED_DIMENSIONS` (absent in layouts written before they existed).
    #[serde(default)]
    pub extended: bool,
}

/// The dimensions the extended layout appends, in order.
pub const EXTENDED_DIMENSIONS: [&str; 8] = [
    "final_ratio",
    "drag_coefficient",
    "max_brake_torque_front_nm",
    "max_brake_torque_rear_nm",
    "max_steer_angle_deg",
    "gear_switch_time_s",
    "track_width_m",
    "tire_friction",
];

impl Default for PhysicsLayout {
    /// The catalogue's maxima: 4 torque points (the firetruck) and 9 gears (the Mercedes coupés).
    fn default() -> Self {
        PhysicsLayout {
            torque_points: 4,
            gears: 9,
            extended: false,
        }
    }
}

/// A profile's raw (unnormalised) physics vector and its mask (1 real, 0 padded).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicsVector {
    pub values: Vec<f64>,
    pub mask: Vec<u8>,
}

impl PhysicsLayout {
    /// Number of dimensions.
    pub fn len(&self) -> usize {
        let extended = if self.extended {
            EXTENDED_DIMENSIONS.len()
        } else {
            0
        };
        3 + 2 * self.torque_points + 1 + 1 + 3 + 1 + 1 + 3 * self.gears + extended
    }

    /// The paper's layout with the extended dimensions appended.
    pub fn extended(self) -> PhysicsLayout {
        PhysicsLayout {
            extended: true,
            ..self
        }
    }

    /// Always false: the vector has fixed entries besides the padded groups.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The stable name of every dimension, in vector order.
    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<String> = ["extent.length_m", "extent.width_m", "extent.height_m"]
            .map(String::from)
            .into();
        for i in 0..self.torque_points {
            names.push(format!("torque[{i}].rpm"));
            names.push(format!("torque[{i}].nm"));
        }
        names.extend(
            [
                "max_rpm",
                "mass_kg",
                "center_of_mass.x_m",
                "center_of_mass.y_m",
                "center_of_mass.z_m",
                "wheelbase_m",
                "wheel_radius_m",
            ]
            .map(String::from),
        );
        for i in 0..self.gears {
            names.push(format!("gear[{i}].ratio"));
            names.push(format!("gear[{i}].up_ratio"));
            names.push(format!("gear[{i}].down_ratio"));
        }
        if self.extended {
            names.extend(EXTENDED_DIMENSIONS.map(String::from));
        }
        names
    }

    /// The raw vector and mask of a profile. A profile with more torque points or gears than
    /// the layout holds is an error, never a silent cut.
    pub fn vector(&self, profile: &VehicleProfile) -> Result<PhysicsVector> {
        let too_small = |what, count, capacity| ProfileError::LayoutTooSmall {
            vehicle: profile.id.clone(),
            what,
            count,
            capacity,
        };
        if profile.torque_curve.len() > self.torque_points {
            return Err(too_small(
                "torque_curve",
                profile.torque_curve.len(),
                self.torque_points,
            ));
        }
        if profile.gears.len() > self.gears {
            return Err(too_small("gears", profile.gears.len(), self.gears));
        }
        let mut out = PhysicsVector {
            values: Vec::with_capacity(self.len()),
            mask: Vec::with_capacity(self.len()),
        };
        let mut push = |value: f64, real: bool| {
            out.values.push(if real { value } else { 0.0 });
            out.mask.push(u8::from(real));
        };
        let e = &profile.extent;
        for x in [e.length_m, e.width_m, e.height_m] {
            push(x, true);
        }
        for i in 0..self.torque_points {
            let p = profile.torque_curve.get(i);
            push(p.map_or(0.0, |p| p.rpm), p.is_some());
            push(p.map_or(0.0, |p| p.torque_nm), p.is_some());
        }
        push(profile.max_rpm, true);
        push(profile.mass_kg, true);
        for c in profile.center_of_mass_m {
            push(c, true);
        }
        push(profile.wheelbase_m, true);
        push(profile.wheel_radius_m, true);
        for i in 0..self.gears {
            let g = profile.gears.get(i);
            push(g.map_or(0.0, |g| g.ratio), g.is_some());
            push(g.map_or(0.0, |g| g.up_ratio), g.is_some());
            push(g.map_or(0.0, |g| g.down_ratio), g.is_some());
        }
        if self.extended {
            for x in [
                profile.final_ratio,
                profile.drag_coefficient,
                profile.max_brake_torque_front_nm,
                profile.max_brake_torque_rear_nm,
                profile.max_steer_angle_deg,
                profile.gear_switch_time_s,
                profile.track_width_m,
                profile.tire_friction,
            ] {
                push(x, true);
            }
        }
        Ok(out)
    }
}
