//! Randomly sampled vehicle physics around the catalogue's train cars, after the MVAdapt
//! paper's sampler: max rpm x U(0.7, 1.5), mass x U(0.5, 1.2), each torque point's torque and
//! each gear ratio x U(0.8, 1.2), a random subset of 1..=n torque points and gears kept, wheel
//! radius U(0.20, 0.50) m, centre-of-mass offsets, and (beyond the paper) the body scaled as a
//! whole by U(0.8, 1.3) (at most 2.9 m wide) and the other properties that change motion: final ratio U(3.0, 5.0),
//! drag coefficient U(0.2, 0.55), brake torque x U(0.4, 1.6) with the rear axle's x U(0.6, 1.0)
//! of that, steer setting U(60, 80) degrees and gear switch time U(0.05, 0.6) s.
//! Draws that fail validation, cannot hold 60 km/h or brake at less than 1 m/s² are rejected.
//! Only `train` cars serve as bases, so holdout vehicles stay unseen.

use rand::Rng;
use rand::SeedableRng;
use rand::seq::index;
use rand_chacha::ChaCha8Rng;

use crate::catalogue::catalogue;
use crate::error::{ProfileError, Result};
use crate::profile::{Role, VehicleProfile};

/// The widest body the sampler makes, m.
pub const MAX_SAMPLED_WIDTH_M: f64 = 2.9;

/// Speed every sampled vehicle must be able to hold, m/s (60 km/h).
pub const MIN_TOP_SPEED_MPS: f64 = 60.0 / 3.6;
/// Brake capacity (brake force over mass) every sampled vehicle must have, m/s²: the weakest
/// catalogue vehicle's (the firetruck, 1.05), so no draw brakes worse than a real profile.
pub const MIN_BRAKE_CAPACITY_MPS2: f64 = 1.0;
/// Draws allowed per requested vehicle before giving up.
const ATTEMPTS_PER_VEHICLE: usize = 200;

/// `count` sampled vehicles; the same seed always gives the same vehicles.
pub fn sample_vehicles(count: usize, seed: u64) -> Result<Vec<VehicleProfile>> {
    let bases: Vec<&VehicleProfile> = catalogue()
        .iter()
        .filter(|p| p.role == Role::Train)
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    draw_valid(count, seed, ATTEMPTS_PER_VEHICLE, |index| {
        let base = bases[rng.random_range(0..bases.len())];
        let candidate = perturb(base, &mut rng, seed, index);
        (candidate.validate().is_empty()
            && candidate.can_hold_speed(MIN_TOP_SPEED_MPS)
            && candidate.max_brake_force_n() / candidate.mass_kg >= MIN_BRAKE_CAPACITY_MPS2)
            .then_some(candidate)
    })
}

/// `count` vehicles from `draw(index)` (the index the next kept vehicle gets), which returns
/// `None` for a candidate it rejects; at most `attempts_per_vehicle` draws per vehicle.
pub(crate) fn draw_valid(
    count: usize,
    seed: u64,
    attempts_per_vehicle: usize,
    mut draw: impl FnMut(usize) -> Option<VehicleProfile>,
) -> Result<Vec<VehicleProfile>> {
    let mut out = Vec::with_capacity(count);
    let mut attempts = 0;
    while out.len() < count {
        if attempts == count * attempts_per_vehicle {
            return Err(ProfileError::SamplerExhausted {
                count,
                seed,
                found: out.len(),
                attempts,
            });
        }
        attempts += 1;
        if let Some(candidate) = draw(out.len()) {
            out.push(candidate);
        }
    }
    Ok(out)
}

/// Keeps a random, order-preserving subset of 1..=len items.
fn keep_subset<T: Copy>(items: &[T], rng: &mut ChaCha8Rng) -> Vec<T> {
    let keep = rng.random_range(1..=items.len());
    let mut picked = index::sample(rng, items.len(), keep).into_vec();
    picked.sort_unstable();
    picked.into_iter().map(|i| items[i]).collect()
}

fn perturb(base: &VehicleProfile, rng: &mut ChaCha8Rng, seed: u64, index: usize) -> VehicleProfile {
    let mut p = base.clone();
    p.id = format!("sampled.s{seed}.{index:04}");
    p.name = format!("Sampled #{index} (from {})", base.name);
    p.role = Role::Train;
    p.sensors = None;

    p.max_rpm *= rng.random_range(0.7..1.5);
    p.mass_kg *= rng.random_range(0.5..1.2);
    p.torque_curve = keep_subset(&base.torque_curve, rng);
    for point in &mut p.torque_curve {
        point.torque_nm *= rng.random_range(0.8..1.2);
    }
    p.gears = keep_subset(&base.gears, rng);
    for gear in &mut p.gears {
        gear.ratio *= rng.random_range(0.8..1.2);
    }
    // Scaling each ratio on its own can swap neighbours; a gearbox is ordered low to high.
    p.gears.sort_by(|a, b| b.ratio.total_cmp(&a.ratio));
    p.wheel_radius_m = rng.random_range(0.20..0.50);

    // No body wider than the widest catalogue vehicle (the firetruck, 2.89 m; road vehicles'
    // legal limit is 2.55-2.6 m): a wider one does not fit a 3.5 m lane.
    let scale = rng
        .random_range(0.8_f64..1.3)
        .min(MAX_SAMPLED_WIDTH_M / base.extent.width_m);
    p.extent.length_m *= scale;
    p.extent.width_m *= scale;
    p.extent.height_m *= scale;
    p.wheelbase_m *= scale;
    p.track_width_m *= scale;
    p.center_of_mass_m = [
        base.center_of_mass_m[0] * scale + rng.random_range(-0.3..0.3),
        base.center_of_mass_m[1] * scale,
        base.center_of_mass_m[2] * scale + rng.random_range(-0.2..0.2),
    ];

    p.final_ratio = rng.random_range(3.0..5.0);
    p.drag_coefficient = rng.random_range(0.2..0.55);
    let brakes = rng.random_range(0.4..1.6);
    p.max_brake_torque_front_nm = base.max_brake_torque_front_nm * brakes;
    p.max_brake_torque_rear_nm =
        base.max_brake_torque_rear_nm * brakes * rng.random_range(0.6..1.0);
    p.max_steer_angle_deg = rng.random_range(60.0..80.0);
    p.gear_switch_time_s = rng.random_range(0.05..0.6);
    p
}
