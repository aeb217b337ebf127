//! `mvcollect vehicles --json` agrees with the schemas crate for every vehicle of a set.

use std::process::Command;

use mvdata_schemas::{PhysicsLayout, VehicleSet};
use mvdata_tests::{binary, succeed};
use serde_json::Value;

fn listing(args: &[&str]) -> Value {
    let out = succeed(
        Command::new(binary("mvdata-collector", "mvcollect"))
            .args(["vehicles", "--json"])
            .args(args),
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn json_listing_carries_profiles_vectors_masks_and_names() {
    let json = listing(&[]);
    let layout = PhysicsLayout::default();
    assert_eq!(json["vehicle_set"], "catalogue");
    let names: Vec<String> = serde_json::from_value(json["dimension_names"].clone()).unwrap();
    assert_eq!(names, layout.names());
    let vehicles = json["vehicles"].as_array().unwrap();
    let expected = VehicleSet::Catalogue.resolve().unwrap();
    assert_eq!(vehicles.len(), 30);
    for (entry, profile) in vehicles.iter().zip(&expected) {
        assert_eq!(entry["id"], profile.id.as_str());
        let back: mvdata_schemas::VehicleProfile =
            serde_json::from_value(entry["profile"].clone()).unwrap();
        assert_eq!(&back, profile);
        let v = layout.vector(profile).unwrap();
        let values: Vec<f64> = serde_json::from_value(entry["physics_vector"].clone()).unwrap();
        let mask: Vec<u8> = serde_json::from_value(entry["physics_mask"].clone()).unwrap();
        assert_eq!(values, v.values, "{}", profile.id);
        assert_eq!(mask, v.mask, "{}", profile.id);
    }
    let firetruck = vehicles
        .iter()
        .find(|v| v["id"] == "vehicle.carlamotors.firetruck")
        .unwrap();
    assert_eq!(firetruck["role"], "train");
    assert!((firetruck["power_to_mass_w_per_kg"].as_f64().unwrap() - 18.4).abs() < 1.0);
}

#[test]
fn sampled_sets_are_the_same_from_the_command_line() {
    let a = listing(&["--vehicle-set", "sampled:5@3"]);
    let b = listing(&["--vehicle-set", "sampled:5@3"]);
    assert_eq!(a, b);
    assert_eq!(a["vehicles"].as_array().unwrap().len(), 5);
    assert_ne!(a, listing(&["--vehicle-set", "sampled:5@4"]));
}

#[test]
fn a_layout_too_small_fails_naming_the_vehicle() {
    let out = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(["vehicles", "--json", "--gears", "5"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(
            "vehicle.lincoln.mkz_2017: gears has 6 entries but the physics vector layout holds 5"
        ),
        "{stderr}"
    );
}

/// `--within`: the catalogue against the train vehicles lists the Microlino's dimensions below
/// the train range (and the Carla Cola's above); against the wide family, nothing. The JSON
/// carries the same as each vehicle's `outside`, and every vehicle's probe and oracle figures.
#[test]
fn within_lists_the_dimensions_outside_a_sets_range() {
    let out = succeed(Command::new(binary("mvdata-collector", "mvcollect")).args([
        "vehicles",
        "--within",
        "train",
        "--extended-physics",
    ]));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("vehicle.micro.microlino: 9 dimension(s) outside train"),
        "{table}"
    );
    assert!(table.contains("mass_kg"), "{table}");
    assert!(
        table.contains("28 of 30 vehicle(s) within train in every one of the 53 dimensions"),
        "{table}"
    );

    let json = listing(&["--within", "wide:40@1", "--extended-physics"]);
    for v in json["vehicles"].as_array().unwrap() {
        assert_eq!(v["outside"], serde_json::json!([]), "{}", v["id"]);
        let probe = &v["probe"];
        assert!(probe["launch_2s_m"].as_f64().unwrap() > 0.5, "{v}");
        assert!(probe["braking_onset_m"].as_f64().unwrap() > 1.0, "{v}");
        assert!(v["oracle"]["brake_mps2"].as_f64().unwrap() > 0.5, "{v}");
    }
    let json = listing(&[
        "--vehicle-set",
        "holdout",
        "--within",
        "train",
        "--extended-physics",
    ]);
    let microlino = json["vehicles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|v| v["id"] == "vehicle.micro.microlino")
        .unwrap();
    let dims: Vec<&str> = microlino["outside"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| o["dimension"].as_str().unwrap())
        .collect();
    assert!(
        dims.contains(&"wheelbase_m") && dims.contains(&"extent.length_m"),
        "{dims:?}"
    );
}

/// The wide family: the same from the command line for a seed, and it reaches the probe's
/// extremes of the catalogue (a launch as short as the Prius's and as long as the Mini 2021's).
#[test]
fn the_wide_family_is_seeded_and_spans_the_catalogues_driving() {
    let a = listing(&["--vehicle-set", "wide:40@1"]);
    assert_eq!(a, listing(&["--vehicle-set", "wide:40@1"]));
    assert_ne!(a, listing(&["--vehicle-set", "wide:40@2"]));
    let launches: Vec<f64> = a["vehicles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["probe"]["launch_2s_m"].as_f64().unwrap())
        .collect();
    let (lo, hi) = launches
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(*x), hi.max(*x)));
    assert!(lo < 1.9 && hi > 15.3, "launches {lo:.2}-{hi:.2} m");
    let ids: Vec<&str> = a["vehicles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids[0], "wide.s1.0000");
}
