//! Sampled vehicle sets: deterministic, valid, varied, around train cars only.

use mvdata_schemas::sampler::{
    MAX_SAMPLED_WIDTH_M, MIN_BRAKE_CAPACITY_MPS2, MIN_TOP_SPEED_MPS, sample_vehicles,
};
use mvdata_schemas::{PhysicsLayout, Role, VehicleSet};

#[test]
fn same_seed_same_vehicles_other_seed_other_vehicles() {
    let a = sample_vehicles(20, 7).unwrap();
    let b = sample_vehicles(20, 7).unwrap();
    let c = sample_vehicles(20, 8).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert_eq!(a.len(), 20);
    // The set syntax resolves to the same draw.
    assert_eq!(
        VehicleSet::Sampled { count: 20, seed: 7 }
            .resolve()
            .unwrap(),
        a
    );
    // A prefix of a longer draw with the same seed is the shorter draw.
    assert_eq!(sample_vehicles(5, 7).unwrap(), a[..5]);
}

#[test]
fn sampled_vehicles_are_valid_and_within_the_sampler_ranges() {
    let layout = PhysicsLayout::default();
    let vehicles = sample_vehicles(200, 1).unwrap();
    let mut torque_counts = std::collections::BTreeSet::new();
    let mut gear_counts = std::collections::BTreeSet::new();
    for p in &vehicles {
        assert!(p.validate().is_empty(), "{}: {:?}", p.id, p.validate());
        assert!(p.can_hold_speed(MIN_TOP_SPEED_MPS), "{}", p.id);
        assert!((0.20..0.50).contains(&p.wheel_radius_m), "{}", p.id);
        assert!(
            p.extent.width_m <= MAX_SAMPLED_WIDTH_M + 1e-9,
            "{}: {}",
            p.id,
            p.extent.width_m
        );
        assert!(
            p.max_brake_force_n() / p.mass_kg >= MIN_BRAKE_CAPACITY_MPS2,
            "{}",
            p.id
        );
        assert_eq!(p.role, Role::Train);
        assert!(p.id.starts_with("sampled.s1."));
        layout.vector(p).unwrap();
        torque_counts.insert(p.torque_curve.len());
        gear_counts.insert(p.gears.len());
        for w in p.gears.windows(2) {
            assert!(w[0].ratio >= w[1].ratio, "{}: gears out of order", p.id);
        }
    }
    // The random subsets actually vary the number of torque points and gears.
    assert!(torque_counts.len() >= 3, "{torque_counts:?}");
    assert!(gear_counts.len() >= 5, "{gear_counts:?}");
    // Masses spread over the sampler's range (x 0.5 .. 1.2 of 513 .. 10000 kg bases).
    let masses: Vec<f64> = vehicles.iter().map(|p| p.mass_kg).collect();
    let min = masses.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = masses.iter().cloned().fold(0.0, f64::max);
    assert!(min < 900.0 && max > 2500.0, "{min} .. {max}");
    // The properties beyond the paper's vector vary too, within their ranges, and each spreads
    // over most of its range.
    let spread = |f: fn(&mvdata_schemas::VehicleProfile) -> f64, lo: f64, hi: f64| {
        let values: Vec<f64> = vehicles.iter().map(f).collect();
        let min = values.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = values.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            min >= lo && max <= hi,
            "{min} .. {max} outside {lo} .. {hi}"
        );
        assert!(
            max - min > 0.8 * (hi - lo),
            "{min} .. {max} barely spread over {lo} .. {hi}"
        );
    };
    spread(|p| p.final_ratio, 3.0, 5.0);
    spread(|p| p.drag_coefficient, 0.2, 0.55);
    spread(|p| p.max_steer_angle_deg, 60.0, 80.0);
    spread(|p| p.gear_switch_time_s, 0.05, 0.6);
    let brakes: Vec<f64> = vehicles
        .iter()
        .map(|p| p.max_brake_torque_front_nm)
        .collect();
    let (lo, hi) = (
        brakes.iter().cloned().fold(f64::INFINITY, f64::min),
        brakes.iter().cloned().fold(0.0, f64::max),
    );
    assert!(lo < 800.0 && hi > 2000.0, "{lo} .. {hi}");
    // Holdout cars are never bases.
    assert!(
        vehicles
            .iter()
            .all(|p| !p.name.contains("Carlacola") && !p.name.contains("Microlino"))
    );
}
