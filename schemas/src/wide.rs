//! The wide sampled family (`--vehicle-set wide:N@SEED`): vehicle physics drawn from ranges
//! that span the whole catalogue, from the Microlino to the fire truck, in every dimension of
//! the extended physics vector, with no catalogue vehicle as a base (so a model trained on it
//! has seen none of them).
//!
//! Each vehicle is drawn property by property, independently within plausible structure:
//! - body: length log-uniform 2.0-9.0 m, width 1.40-2.90 m (within 0.95 of the length),
//!   height 1.30-3.90 m, wheelbase 0.50-0.72 of the length, track 0.68-0.96 of the width,
//!   wheel radius 0.24-0.58 m, centre of mass x -0.25-1.05 m, y 0, z -1.25 to -0.15 m;
//! - mass log-uniform 450-11,000 kg;
//! - engine: max rpm log-uniform 3,000-16,000; 1-4 torque points, the first at -40-650 rpm,
//!   each next 250-6,000 rpm higher (log-uniform), torques of a peak (log-uniform 150-1,700 Nm)
//!   times 0.05-1 (one point at the peak);
//! - gears: 1-9, the first ratio 0.9-5.5, the top one 0.55-1.05 (geometric between), shift
//!   ratios up 0.3-0.7 and down 0.15-0.55 of max rpm (the top gear's 0), switch time 0-0.65 s;
//!   final ratio 3.3-4.3;
//! - brakes: front torque log-uniform 1,000-4,400 Nm, rear 0.35-1.05 of it; drag coefficient
//!   0.12-0.55; steer setting 65-90 degrees; tyre friction 3.2-3.8.
//!
//! Draws that fail validation, cannot hold 60 km/h, launch at less than 0.4 m/s² at the
//! controller's throttle cap or brake at less than 0.85 m/s² (weaker than the fire truck's
//! 1.05, so its braking lies inside the family's) are drawn again. Then the set is made to span the catalogue: in each dimension the set does not
//! reach a catalogue vehicle's value (below the lowest or above the highest), the vehicle
//! nearest that end is moved just past it (by up to 5 % of the catalogue's range), if it
//! stays valid and drivable; else the next nearest. The same count and seed always give the
//! same vehicles.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::catalogue::catalogue;
use crate::coverage::Span;
use crate::error::{ProfileError, Result};
use crate::physics_vector::PhysicsLayout;
use crate::profile::{Extent, Gear, Role, SteerPoint, TorquePoint, VehicleProfile};
use crate::sampler::{MIN_TOP_SPEED_MPS, draw_valid};

/// Draws allowed per requested vehicle before giving up.
const ATTEMPTS_PER_VEHICLE: usize = 500;
/// The widest body drawn, m (a 3.5 m lane's).
const MAX_WIDTH_M: f64 = 2.9;
/// The weakest brakes drawn (brake force over mass), m/s².
const MIN_BRAKE_CAPACITY_MPS2: f64 = 0.85;
/// The weakest launch drawn: at the fixed controller's throttle cap (0.75), from 2 m/s, after
/// drag and rolling resistance, m/s².
const MIN_LAUNCH_MPS2: f64 = 0.4;
const THROTTLE_CAP: f64 = 0.75;
/// A move past the catalogue's end is at most this share of its range.
const PAST_END_SHARE: f64 = 0.05;

/// The layout whose every dimension the family spans (the catalogue's torque points and
/// gears, with the extended properties).
pub fn layout() -> PhysicsLayout {
    PhysicsLayout::default().extended()
}

/// `count` vehicles of the wide family; the same count and seed give the same vehicles.
pub fn sample_wide(count: usize, seed: u64) -> Result<Vec<VehicleProfile>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5749_4445);
    let mut out = draw_valid(count, seed, ATTEMPTS_PER_VEHICLE, |index| {
        Some(draw(&mut rng, seed, index)).filter(drivable)
    })?;
    span_catalogue(&mut out, &mut rng)?;
    Ok(out)
}

/// Valid, holds 60 km/h, launches and brakes at least at the family's floors.
fn drivable(p: &VehicleProfile) -> bool {
    let launch_mps2 = (THROTTLE_CAP * p.max_drive_force_n(2.0) - p.resistance_n(2.0)) / p.mass_kg;
    p.validate().is_empty()
        && p.can_hold_speed(MIN_TOP_SPEED_MPS)
        && launch_mps2 >= MIN_LAUNCH_MPS2
        && p.max_brake_force_n() / p.mass_kg >= MIN_BRAKE_CAPACITY_MPS2
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo.ln()..hi.ln()).exp()
}

fn draw(rng: &mut ChaCha8Rng, seed: u64, index: usize) -> VehicleProfile {
    let length_m = log_uniform(rng, 2.0, 9.0);
    let width_m = rng
        .random_range(1.40..MAX_WIDTH_M)
        .min(0.95 * length_m)
        .max(1.40);
    let height_m = rng.random_range(1.30..3.90);
    let extent = Extent {
        length_m,
        width_m,
        height_m,
    };
    let max_rpm = log_uniform(rng, 3000.0, 16000.0);
    let points = rng.random_range(1..=4usize);
    let peak_nm = log_uniform(rng, 150.0, 1700.0);
    let peak_at = rng.random_range(0..points);
    let mut rpm = rng.random_range(-40.0..650.0);
    let torque_curve = (0..points)
        .map(|i| {
            if i > 0 {
                rpm += log_uniform(rng, 250.0, 6000.0);
            }
            let share = if i == peak_at {
                1.0
            } else {
                rng.random_range(0.05..1.0)
            };
            TorquePoint {
                rpm,
                torque_nm: peak_nm * share,
            }
        })
        .collect();
    let count = rng.random_range(1..=9usize);
    let first = rng.random_range(0.9..5.5);
    let top = rng.random_range(0.55_f64..1.05).min(first);
    let gears = (0..count)
        .map(|i| {
            let t = if count == 1 {
                0.0
            } else {
                i as f64 / (count - 1) as f64
            };
            let last = i + 1 == count;
            Gear {
                ratio: first * (top / first).powf(t),
                up_ratio: if last {
                    0.0
                } else {
                    rng.random_range(0.3..0.7)
                },
                down_ratio: if last {
                    0.0
                } else {
                    rng.random_range(0.15..0.55)
                },
            }
        })
        .collect();
    let brake_front_nm = log_uniform(rng, 1000.0, 4400.0);
    VehicleProfile {
        id: format!("wide.s{seed}.{index:04}"),
        name: format!("Wide sampled #{index}"),
        role: Role::Train,
        extent,
        mass_kg: log_uniform(rng, 450.0, 11000.0),
        max_rpm,
        torque_curve,
        final_ratio: rng.random_range(3.3..4.3),
        gears,
        gear_switch_time_s: rng.random_range(0.0..0.65),
        drag_coefficient: rng.random_range(0.12..0.55),
        center_of_mass_m: [
            rng.random_range(-0.25..1.05),
            0.0,
            rng.random_range(-1.25..-0.15),
        ],
        wheelbase_m: length_m * rng.random_range(0.50..0.72),
        track_width_m: width_m * rng.random_range(0.68..0.96),
        wheel_radius_m: rng.random_range(0.24..0.58),
        tire_friction: rng.random_range(3.2..3.8),
        max_steer_angle_deg: rng.random_range(65.0..90.0),
        steering_curve: [
            (0.0, 1.0),
            (5.555556, 0.9),
            (16.666667, 0.8),
            (33.333333, 0.7),
        ]
        .into_iter()
        .map(|(speed_mps, factor)| SteerPoint { speed_mps, factor })
        .collect(),
        max_brake_torque_front_nm: brake_front_nm,
        max_brake_torque_rear_nm: brake_front_nm * rng.random_range(0.35..1.05),
        sensors: None,
    }
}

/// The value of dimension `name` of a profile, for setting (None where it has no such entry).
fn entry<'a>(p: &'a mut VehicleProfile, name: &str) -> Option<&'a mut f64> {
    let indexed = |prefix: &str| -> Option<(usize, String)> {
        let rest = name.strip_prefix(prefix)?;
        let (i, field) = rest.split_once("].")?;
        Some((i.parse().ok()?, field.to_owned()))
    };
    if let Some((i, field)) = indexed("torque[") {
        let t = p.torque_curve.get_mut(i)?;
        return match field.as_str() {
            "rpm" => Some(&mut t.rpm),
            "nm" => Some(&mut t.torque_nm),
            _ => None,
        };
    }
    if let Some((i, field)) = indexed("gear[") {
        let g = p.gears.get_mut(i)?;
        return match field.as_str() {
            "ratio" => Some(&mut g.ratio),
            "up_ratio" => Some(&mut g.up_ratio),
            "down_ratio" => Some(&mut g.down_ratio),
            _ => None,
        };
    }
    Some(match name {
        "extent.length_m" => &mut p.extent.length_m,
        "extent.width_m" => &mut p.extent.width_m,
        "extent.height_m" => &mut p.extent.height_m,
        "max_rpm" => &mut p.max_rpm,
        "mass_kg" => &mut p.mass_kg,
        "center_of_mass.x_m" => &mut p.center_of_mass_m[0],
        "center_of_mass.y_m" => &mut p.center_of_mass_m[1],
        "center_of_mass.z_m" => &mut p.center_of_mass_m[2],
        "wheelbase_m" => &mut p.wheelbase_m,
        "wheel_radius_m" => &mut p.wheel_radius_m,
        "final_ratio" => &mut p.final_ratio,
        "drag_coefficient" => &mut p.drag_coefficient,
        "max_brake_torque_front_nm" => &mut p.max_brake_torque_front_nm,
        "max_brake_torque_rear_nm" => &mut p.max_brake_torque_rear_nm,
        "max_steer_angle_deg" => &mut p.max_steer_angle_deg,
        "gear_switch_time_s" => &mut p.gear_switch_time_s,
        "track_width_m" => &mut p.track_width_m,
        "tire_friction" => &mut p.tire_friction,
        _ => return None,
    })
}

/// Moves vehicles of `set` so that in every dimension it reaches the catalogue's lowest and
/// highest value.
fn span_catalogue(set: &mut [VehicleProfile], rng: &mut ChaCha8Rng) -> Result<()> {
    let layout = layout();
    let target = Span::of(catalogue(), layout)?;
    for (d, name) in target.names.iter().enumerate() {
        let Some((lo, hi)) = target.ranges[d] else {
            continue;
        };
        let reach = (hi - lo).max(lo.abs().max(hi.abs()) * 0.02).max(1e-3);
        for low_end in [true, false] {
            let span = Span::of(set, layout)?;
            let covered =
                span.ranges[d].is_some_and(|(a, b)| if low_end { a <= lo } else { b >= hi });
            if covered {
                continue;
            }
            let past = rng.random_range(0.0..PAST_END_SHARE) * reach;
            let value = if low_end { lo - past } else { hi + past };
            // Nearest that end first: the least moved.
            let mut order: Vec<(f64, usize)> = set
                .iter_mut()
                .enumerate()
                .filter_map(|(i, p)| entry(p, name).map(|x| ((*x - value).abs(), i)))
                .collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let moved = order.into_iter().any(|(_, i)| {
                let mut p = set[i].clone();
                for v in [value, if low_end { lo } else { hi }] {
                    if let Some(x) = entry(&mut p, name) {
                        *x = v;
                    }
                    if drivable(&p) {
                        set[i] = p;
                        return true;
                    }
                }
                false
            });
            if !moved {
                return Err(ProfileError::SamplerSpan {
                    dimension: name.clone(),
                    value: if low_end { lo } else { hi },
                    count: set.len(),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_family_spans_every_catalogue_vehicle_in_every_dimension() {
        for (count, seed) in [(24, 0), (40, 1), (64, 7), (80, 3), (16, 11)] {
            let set = sample_wide(count, seed).unwrap();
            assert_eq!(set.len(), count);
            let span = Span::of(&set, layout()).unwrap();
            for p in catalogue() {
                let out = span.outside(p, layout()).unwrap();
                assert_eq!(out, vec![], "wide:{count}@{seed} does not span {}", p.id);
            }
            for p in &set {
                assert!(drivable(p), "{}", p.id);
                assert!(p.id.starts_with(&format!("wide.s{seed}.")));
            }
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_vehicles_and_another_seed_others() {
        let a = sample_wide(20, 5).unwrap();
        assert_eq!(a, sample_wide(20, 5).unwrap());
        let b = sample_wide(20, 6).unwrap();
        assert_ne!(a[0].mass_kg, b[0].mass_kg);
        // Properties vary independently: both light and heavy long vehicles occur.
        let set = sample_wide(80, 3).unwrap();
        let masses: Vec<f64> = set.iter().map(|p| p.mass_kg).collect();
        assert!(masses.iter().any(|m| *m < 800.0) && masses.iter().any(|m| *m > 6000.0));
    }
}
