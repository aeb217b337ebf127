//! The physics vector layout: length, order, names, padding and mask.

use mvdata_schemas::{PhysicsLayout, ProfileError, catalogue};

fn mkz() -> mvdata_schemas::VehicleProfile {
    catalogue()
        .iter()
        .find(|p| p.id == "vehicle.lincoln.mkz_2017")
        .unwrap()
        .clone()
}

#[test]
fn default_layout_has_45_named_dimensions() {
    let layout = PhysicsLayout::default();
    assert_eq!((layout.torque_points, layout.gears), (4, 9));
    assert_eq!(layout.len(), 3 + 8 + 1 + 1 + 3 + 1 + 1 + 27);
    let names = layout.names();
    assert_eq!(names.len(), layout.len());
    assert_eq!(
        &names[..5],
        [
            "extent.length_m",
            "extent.width_m",
            "extent.height_m",
            "torque[0].rpm",
            "torque[0].nm"
        ]
    );
    assert_eq!(names[8], "torque[2].nm");
    assert_eq!(names[11], "max_rpm");
    assert_eq!(names[12], "mass_kg");
    assert_eq!(
        names[13..16],
        [
            "center_of_mass.x_m",
            "center_of_mass.y_m",
            "center_of_mass.z_m"
        ]
    );
    assert_eq!(names[16], "wheelbase_m");
    assert_eq!(names[17], "wheel_radius_m");
    assert_eq!(
        names[18..21],
        ["gear[0].ratio", "gear[0].up_ratio", "gear[0].down_ratio"]
    );
    assert_eq!(names[44], "gear[8].down_ratio");
    let unique: std::collections::BTreeSet<_> = names.iter().collect();
    assert_eq!(unique.len(), names.len());
}

#[test]
fn vector_values_padding_and_mask() {
    let layout = PhysicsLayout::default();
    let v = layout.vector(&mkz()).unwrap();
    assert_eq!(v.values.len(), 45);
    assert_eq!(v.mask.len(), 45);
    assert_eq!(&v.values[..3], [4.9017, 2.1283, 1.5107]);
    // Three real torque points, the fourth padded.
    assert_eq!(
        &v.values[3..11],
        [0.0, 400.0, 3000.0, 540.0, 8361.793, 389.075, 0.0, 0.0]
    );
    assert_eq!(&v.mask[3..11], [1, 1, 1, 1, 1, 1, 0, 0]);
    assert_eq!(v.values[11], 6800.0);
    assert_eq!(v.values[12], 1720.0);
    assert_eq!(&v.values[13..16], [0.6, 0.0, -0.3]);
    assert_eq!(v.values[16], 2.8711);
    assert!((v.values[17] - 0.355).abs() < 1e-12);
    // Six real gears, three padded.
    assert_eq!(&v.values[18..21], [4.584, 0.35, 0.2]);
    assert_eq!(&v.values[33..36], [0.746, 0.0, 0.0]);
    assert_eq!(&v.mask[18..36], [1; 18]);
    assert_eq!(&v.mask[36..], [0; 9]);
    assert_eq!(&v.values[36..], [0.0; 9]);
    // Padded entries are exactly the masked ones.
    for (value, mask) in v.values.iter().zip(&v.mask) {
        if *mask == 0 {
            assert_eq!(*value, 0.0);
        }
    }
}

#[test]
fn custom_layout_and_overflow_is_an_error() {
    let small = PhysicsLayout {
        torque_points: 3,
        gears: 6,
        extended: false,
    };
    assert_eq!(small.len(), 3 + 6 + 7 + 18);
    let v = small.vector(&mkz()).unwrap();
    assert!(v.mask.iter().all(|m| *m == 1));

    let too_small = PhysicsLayout {
        torque_points: 3,
        gears: 5,
        extended: false,
    };
    match too_small.vector(&mkz()) {
        Err(ProfileError::LayoutTooSmall {
            what,
            count,
            capacity,
            ..
        }) => {
            assert_eq!((what, count, capacity), ("gears", 6, 5));
        }
        other => panic!("expected LayoutTooSmall, got {other:?}"),
    }
    let err = PhysicsLayout {
        torque_points: 2,
        gears: 9,
        extended: false,
    }
    .vector(&mkz())
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("vehicle.lincoln.mkz_2017") && err.contains("torque_curve has 3"),
        "{err}"
    );
}

#[test]
fn every_catalogue_vehicle_fits_the_default_layout() {
    let layout = PhysicsLayout::default();
    for p in catalogue() {
        let v = layout.vector(p).unwrap();
        let real = v.mask.iter().filter(|m| **m == 1).count();
        assert_eq!(
            real,
            3 + 2 * p.torque_curve.len() + 7 + 3 * p.gears.len(),
            "{}",
            p.id
        );
    }
}

#[test]
fn the_extended_layout_appends_the_properties_that_change_motion() {
    let paper = PhysicsLayout::default();
    let extended = paper.extended();
    let mkz = mkz();
    let (a, b) = (paper.vector(&mkz).unwrap(), extended.vector(&mkz).unwrap());
    assert_eq!(extended.len(), paper.len() + 8);
    // The paper's dimensions come first, unchanged.
    assert_eq!(&b.values[..paper.len()], &a.values[..]);
    assert_eq!(&extended.names()[..paper.len()], &paper.names()[..]);
    let tail: Vec<(String, f64)> = extended.names()[paper.len()..]
        .iter()
        .cloned()
        .zip(b.values[paper.len()..].iter().copied())
        .collect();
    assert_eq!(
        tail,
        [
            ("final_ratio", 4.0),
            ("drag_coefficient", 0.3),
            ("max_brake_torque_front_nm", 1500.0),
            ("max_brake_torque_rear_nm", 1500.0),
            ("max_steer_angle_deg", 70.0),
            ("gear_switch_time_s", 0.5),
            ("track_width_m", 1.5643),
            ("tire_friction", 3.5),
        ]
        .map(|(n, v)| (n.to_string(), v))
    );
    // The paper's part is masked as before (the MKZ's padded gears), the appended part is real.
    assert_eq!(&b.mask[..paper.len()], &a.mask[..]);
    assert!(b.mask[paper.len()..].iter().all(|m| *m == 1));
    // A layout written before the field existed reads as the paper's.
    let old: PhysicsLayout = serde_json::from_str(r#"{"torque_points": 4, "gears": 9}"#).unwrap();
    assert_eq!(old, paper);
}
