//! `mvcollect vehicles --json` agrees with the schemas crate for every vehicle of a set.

use std::process::Command;

use mvdata_schemas::{PhysicsLayout, VehicleSet};
use mvdata_tests::binary;
use serde_json::Value;

fn listing(args: &[&str]) -> Value {
    let out = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(["vehicles", "--json"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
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
