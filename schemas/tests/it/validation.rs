//! Each validation rule has a failing example whose message names the file, vehicle and field.

use mvdata_schemas::catalogue::check_profiles;
use mvdata_schemas::{ProfileError, parse_profiles};

const GOOD: &str = r#"
[[vehicle]]
id = "vehicle.test.car"
name = "Test car"
role = "train"
extent = { length_m = 4.5, width_m = 1.9, height_m = 1.5 }
mass_kg = 1500.0
max_rpm = 6000.0
final_ratio = 4.0
gear_switch_time_s = 0.5
drag_coefficient = 0.3
center_of_mass_m = [0.2, 0.0, -0.3]
wheelbase_m = 2.8
track_width_m = 1.6
wheel_radius_m = 0.35
tire_friction = 3.5
max_steer_angle_deg = 70.0
max_brake_torque_front_nm = 1500.0
max_brake_torque_rear_nm = 1500.0
torque_curve = [ { rpm = 0.0, torque_nm = 400.0 }, { rpm = 5000.0, torque_nm = 300.0 } ]
steering_curve = [ { speed_mps = 0.0, factor = 1.0 }, { speed_mps = 30.0, factor = 0.7 } ]
gears = [ { ratio = 3.0, up_ratio = 0.35, down_ratio = 0.2 }, { ratio = 1.0, up_ratio = 0.0, down_ratio = 0.0 } ]
"#;

fn with(old: &str, new: &str) -> String {
    assert!(GOOD.contains(old), "fixture lacks {old}");
    GOOD.replacen(old, new, 1)
}

#[test]
fn the_fixture_is_valid() {
    let profiles = parse_profiles(GOOD, "good.toml").unwrap();
    assert_eq!(profiles.len(), 1);
    assert_eq!(
        profiles[0].sensor_mounts().camera_m[2],
        1.5 + (2.0 - 1.5107)
    );
}

/// (what is broken, the text, words every message must contain)
fn broken_cases() -> Vec<(&'static str, String, Vec<&'static str>)> {
    vec![
        ("negative mass", with("mass_kg = 1500.0", "mass_kg = -3.0"), vec!["`mass_kg`", "-3", "positive"]),
        ("NaN mass", with("mass_kg = 1500.0", "mass_kg = nan"), vec!["`mass_kg`", "NaN", "finite"]),
        ("infinite rpm", with("max_rpm = 6000.0", "max_rpm = inf"), vec!["`max_rpm`", "inf"]),
        ("zero wheel radius", with("wheel_radius_m = 0.35", "wheel_radius_m = 0.0"), vec!["`wheel_radius_m`", "positive"]),
        (
            "unsorted torque curve",
            with("{ rpm = 5000.0, torque_nm = 300.0 }", "{ rpm = 0.0, torque_nm = 300.0 }"),
            vec!["`torque_curve[1].rpm`", "strictly increasing"],
        ),
        ("no gears", with("gears = [ {", "gears = [] \nunused = [ {"), vec!["unused"]),
        (
            "empty gear list",
            GOOD.replace(
                "gears = [ { ratio = 3.0, up_ratio = 0.35, down_ratio = 0.2 }, { ratio = 1.0, up_ratio = 0.0, down_ratio = 0.0 } ]",
                "gears = []",
            ),
            vec!["`gears`", "at least one"],
        ),
        ("wheelbase longer than the body", with("wheelbase_m = 2.8", "wheelbase_m = 4.6"), vec!["`wheelbase_m`", "4.6", "shorter than the length"]),
        (
            "centre of mass outside the body",
            with("center_of_mass_m = [0.2, 0.0, -0.3]", "center_of_mass_m = [3.0, 0.0, -0.3]"),
            vec!["`center_of_mass_m.x`", "3", "inside the body"],
        ),
        ("unknown field", with("mass_kg = 1500.0", "mass_kg = 1500.0\nmass_lb = 3300.0"), vec!["unknown field `mass_lb`"]),
        ("missing field", with("max_rpm = 6000.0\n", ""), vec!["missing field `max_rpm`"]),
        ("wrong type", with("mass_kg = 1500.0", "mass_kg = \"heavy\""), vec!["`mass_kg`", "heavy"]),
        ("bad role", with("role = \"train\"", "role = \"test\""), vec!["`role`", "test"]),
        ("steer factor above one", with("factor = 0.7", "factor = 1.7"), vec!["`steering_curve[1].factor`", "1.7"]),
        ("gear up ratio above one", with("up_ratio = 0.35", "up_ratio = 1.35"), vec!["`gears[0].up_ratio`", "1.35"]),
        ("negative gear ratio", with("ratio = 3.0", "ratio = -3.0"), vec!["`gears[0].ratio`", "-3"]),
        ("id escaping a directory", with("id = \"vehicle.test.car\"", "id = \"../etc/passwd\""), vec!["`id`", "../etc/passwd"]),
        ("id with a slash", with("id = \"vehicle.test.car\"", "id = \"a/b\""), vec!["`id`", "a/b"]),
        ("empty file", String::new(), vec!["no vehicles"]),
        ("not TOML", "this is { not toml".into(), vec!["not valid TOML"]),
        ("vehicle not a table array", "vehicle = 3".into(), vec!["array of tables"]),
        ("torque as a string", with("torque_nm = 400.0", "torque_nm = \"a lot\""), vec!["`torque_curve[0].torque_nm`", "a lot"]),
        (
            "no brakes",
            with("max_brake_torque_front_nm = 1500.0\nmax_brake_torque_rear_nm = 1500.0", "max_brake_torque_front_nm = 0.0\nmax_brake_torque_rear_nm = 0.0"),
            vec!["`max_brake_torque_front_nm`", "both be zero"],
        ),
        (
            "two vehicles with one id",
            format!("{GOOD}\n{}", &GOOD[GOOD.find("[[vehicle]]").unwrap()..]),
            vec!["`id`", "twice"],
        ),
    ]
}

#[test]
fn every_broken_profile_is_rejected_with_a_precise_message() {
    for (what, text, needles) in broken_cases() {
        let err = parse_profiles(&text, "cars.toml").expect_err(what);
        let msg = err.to_string();
        assert!(msg.starts_with("cars.toml: "), "{what}: {msg}");
        for needle in needles {
            assert!(msg.contains(needle), "{what}: `{needle}` not in: {msg}");
        }
        // Once past TOML syntax, the vehicle is named (by id when the table has one).
        if matches!(err, ProfileError::Invalid { .. }) {
            assert!(msg.contains("vehicle "), "{what}: {msg}");
        }
    }
}

#[test]
fn errors_name_the_vehicle_id() {
    let err = parse_profiles(&with("mass_kg = 1500.0", "mass_kg = -1.0"), "f.toml").unwrap_err();
    assert_eq!(
        err.to_string(),
        "f.toml: vehicle vehicle.test.car: field `mass_kg` = -1: must be positive"
    );
    let err = parse_profiles(&with("mass_kg = 1500.0", "mass_kg = \"x\""), "f.toml").unwrap_err();
    assert!(
        err.to_string()
            .starts_with("f.toml: vehicle vehicle.test.car: field `mass_kg`: invalid type"),
        "{err}"
    );
}

#[test]
fn check_collects_every_error() {
    let text =
        with("mass_kg = 1500.0", "mass_kg = -1.0").replace("max_rpm = 6000.0", "max_rpm = 0.0");
    let errors = check_profiles(&text, "f.toml").unwrap_err();
    let fields: Vec<String> = errors
        .iter()
        .filter_map(|e| match e {
            ProfileError::Invalid { field, .. } => Some(field.clone()),
            _ => None,
        })
        .collect();
    assert_eq!(fields, ["mass_kg", "max_rpm"]);
}

#[test]
fn reading_a_missing_file_names_it() {
    let err =
        mvdata_schemas::read_profiles(std::path::Path::new("/nonexistent/cars.toml")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/cars.toml"), "{err}");
}
