//! The embedded catalogue matches the CARLA 0.9.12 reference numbers.

use mvdata_schemas::{Role, VehicleProfile, VehicleSet, catalogue};

fn get(id: &str) -> &'static VehicleProfile {
    catalogue()
        .iter()
        .find(|p| p.id == id)
        .unwrap_or_else(|| panic!("{id} missing"))
}

#[test]
fn catalogue_has_thirty_valid_four_wheelers() {
    let cat = catalogue();
    assert_eq!(cat.len(), 30);
    for p in cat {
        assert!(p.validate().is_empty(), "{}: {:?}", p.id, p.validate());
        assert!(p.id.starts_with("vehicle."), "{}", p.id);
    }
    // The two-wheelers of the reference are excluded.
    for two_wheeler in [
        "vehicle.harley-davidson.low_rider",
        "vehicle.yamaha.yzf",
        "vehicle.bh.crossbike",
    ] {
        assert!(cat.iter().all(|p| p.id != two_wheeler));
    }
}

#[test]
fn spot_checks_match_the_reference() {
    // (id, mass kg, max rpm, gears, torque points, wheelbase m, wheel radius m, length m)
    let expected = [
        (
            "vehicle.lincoln.mkz_2017",
            1720.0,
            6800.0,
            6,
            3,
            2.8711,
            0.355,
            4.9017,
        ),
        (
            "vehicle.carlamotors.firetruck",
            10000.0,
            5000.0,
            6,
            4,
            5.0006,
            0.57,
            8.468,
        ),
        (
            "vehicle.micro.microlino",
            513.0,
            8000.0,
            1,
            2,
            1.5423,
            0.25,
            2.2073,
        ),
        (
            "vehicle.carlamotors.carlacola",
            4600.0,
            3200.0,
            5,
            3,
            2.6689,
            0.46,
            5.2038,
        ),
        (
            "vehicle.mercedes.coupe",
            1405.0,
            6500.0,
            9,
            3,
            3.2886,
            0.395,
            5.0268,
        ),
        (
            "vehicle.tesla.model3",
            1845.0,
            15000.0,
            1,
            3,
            3.0046,
            0.37,
            4.7918,
        ),
    ];
    for (id, mass, rpm, gears, torque_points, wheelbase, radius, length) in expected {
        let p = get(id);
        assert_eq!(p.mass_kg, mass, "{id}");
        assert_eq!(p.max_rpm, rpm, "{id}");
        assert_eq!(p.gears.len(), gears, "{id}");
        assert_eq!(p.torque_curve.len(), torque_points, "{id}");
        assert_eq!(p.wheelbase_m, wheelbase, "{id}");
        assert!((p.wheel_radius_m - radius).abs() < 1e-12, "{id}");
        assert_eq!(p.extent.length_m, length, "{id}");
    }
    let mkz = get("vehicle.lincoln.mkz_2017");
    assert_eq!(mkz.torque_curve[1].rpm, 3000.0);
    assert_eq!(mkz.torque_curve[1].torque_nm, 540.0);
    assert_eq!(mkz.gears[0].ratio, 4.584);
    assert_eq!(mkz.gears[0].up_ratio, 0.35);
    assert_eq!(mkz.center_of_mass_m, [0.6, 0.0, -0.3]);
    // Steering curve converted from km/h: 20 km/h -> 5.5556 m/s at factor 0.9.
    assert!((mkz.steering_curve[1].speed_mps - 20.0 / 3.6).abs() < 1e-6);
    assert_eq!(mkz.steering_curve[1].factor, 0.9);
    // The VW T2 has 4000 N m front and 1500 N m rear brakes.
    let t2 = get("vehicle.volkswagen.t2");
    assert_eq!(
        (t2.max_brake_torque_front_nm, t2.max_brake_torque_rear_nm),
        (4000.0, 1500.0)
    );
}

#[test]
fn roles_and_sets() {
    let holdout = VehicleSet::Holdout.resolve().unwrap();
    let ids: Vec<_> = holdout.iter().map(|p| p.id.as_str()).collect();
    assert_eq!(
        ids,
        ["vehicle.carlamotors.carlacola", "vehicle.micro.microlino"]
    );
    assert!(holdout.iter().all(|p| p.role == Role::Holdout));
    let train = VehicleSet::Train.resolve().unwrap();
    assert_eq!(train.len(), 28);
    assert!(train.iter().all(|p| p.role == Role::Train));
    assert_eq!(VehicleSet::Catalogue.resolve().unwrap().len(), 30);
}

#[test]
fn vehicle_set_parsing() {
    assert_eq!(
        "catalogue".parse::<VehicleSet>().unwrap(),
        VehicleSet::Catalogue
    );
    assert_eq!(
        "sampled:12".parse::<VehicleSet>().unwrap(),
        VehicleSet::Sampled { count: 12, seed: 0 }
    );
    assert_eq!(
        "sampled:3@77".parse::<VehicleSet>().unwrap(),
        VehicleSet::Sampled { count: 3, seed: 77 }
    );
    assert_eq!(
        "my/cars.toml".parse::<VehicleSet>().unwrap(),
        VehicleSet::File("my/cars.toml".into())
    );
    let ids = "ids:vehicle.micro.microlino, vehicle.lincoln.mkz_2017"
        .parse::<VehicleSet>()
        .unwrap();
    assert_eq!(
        ids.to_string(),
        "ids:vehicle.micro.microlino,vehicle.lincoln.mkz_2017"
    );
    let resolved: Vec<_> = ids.resolve().unwrap().into_iter().map(|p| p.id).collect();
    assert_eq!(
        resolved,
        ["vehicle.micro.microlino", "vehicle.lincoln.mkz_2017"]
    );
    let err = "ids:vehicle.lincoln.mkz_2017,vehicle.nope"
        .parse::<VehicleSet>()
        .unwrap()
        .resolve()
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`vehicle.nope` is not a catalogue vehicle"),
        "{err}"
    );
    for bad in [
        "catalog",
        "sampled:",
        "sampled:0",
        "sampled:x",
        "sampled:3@-1",
        "ids:",
        "ids:,",
        "",
    ] {
        let err = bad.parse::<VehicleSet>().unwrap_err().to_string();
        assert!(err.contains(&format!("`{bad}`")), "{bad}: {err}");
    }
}

#[test]
fn derived_performance_follows_the_physics_notes() {
    // shared/guides/physics-notes.md: peak power kW and W/kg for a few vehicles.
    for (id, kw, w_per_kg) in [
        ("vehicle.lincoln.mkz_2017", 307.0, 179.0),
        ("vehicle.carlamotors.firetruck", 184.0, 18.0),
        ("vehicle.toyota.prius", 96.0, 54.0),
        ("vehicle.micro.microlino", 35.0, 67.0),
    ] {
        let p = get(id);
        assert!(
            (p.peak_power_w() / 1000.0 - kw).abs() < 1.5,
            "{id}: {}",
            p.peak_power_w()
        );
        assert!((p.power_to_mass_w_per_kg() - w_per_kg).abs() < 1.5, "{id}");
    }
    // Every catalogue car can hold 60 km/h; none can hold 400 km/h.
    for p in catalogue() {
        assert!(p.can_hold_speed(60.0 / 3.6), "{}", p.id);
        assert!(!p.can_hold_speed(400.0 / 3.6), "{}", p.id);
    }
}

#[test]
fn default_sensor_mounts_scale_with_the_vehicle() {
    let mkz = get("vehicle.lincoln.mkz_2017").sensor_mounts();
    assert!((mkz.camera_m[0] - -1.5).abs() < 1e-9);
    assert!((mkz.camera_m[2] - 2.0).abs() < 1e-9);
    assert!((mkz.lidar_m[2] - 2.5).abs() < 1e-9);
    let truck = get("vehicle.carlamotors.firetruck").sensor_mounts();
    let tiny = get("vehicle.micro.microlino").sensor_mounts();
    assert!(truck.camera_m[2] > mkz.camera_m[2] + 2.0);
    assert!(tiny.lidar_m[2] < mkz.lidar_m[2]);
    assert!(truck.camera_m[0] < mkz.camera_m[0]);
}

#[test]
fn profiles_round_trip_through_toml() {
    let text = mvdata_schemas::catalogue::to_toml(catalogue());
    let back = mvdata_schemas::parse_profiles(&text, "roundtrip").unwrap();
    assert_eq!(back, catalogue());
}
