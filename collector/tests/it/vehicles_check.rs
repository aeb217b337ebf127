//! `mvcollect vehicles --check FILE` and the main job's vehicle-set resolution.

use std::process::{Command, Output};

fn mvcollect(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mvcollect"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn check_accepts_the_catalogue_written_back_and_rejects_a_broken_file() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("cars.toml");
    let catalogue = mvdata_schemas::catalogue::to_toml(mvdata_schemas::catalogue());
    std::fs::write(&good, &catalogue).unwrap();
    let out = mvcollect(&["vehicles", "--check", good.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("30 valid vehicle profile(s)"));

    let bad = dir.path().join("bad.toml");
    let broken = catalogue
        .replacen("mass_kg = 1720.0", "mass_kg = -1720.0", 1)
        .replacen("wheelbase_m = 2.5065", "wheelbase_m = 9.0", 1);
    std::fs::write(&bad, broken).unwrap();
    let out = mvcollect(&["vehicles", "--check", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let bad_name = bad.display().to_string();
    assert!(
        stderr.contains(&format!(
            "{bad_name}: vehicle vehicle.lincoln.mkz_2017: field `mass_kg` = -1720"
        )),
        "{stderr}"
    );
    assert!(
        stderr.contains("vehicle vehicle.audi.a2: field `wheelbase_m` = 9"),
        "{stderr}"
    );
    assert!(stderr.contains("2 error(s)"), "{stderr}");
}

#[test]
fn check_of_a_missing_file_names_it() {
    let out = mvcollect(&["vehicles", "--check", "/no/such/cars.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/no/such/cars.toml"));
}

#[test]
fn a_user_file_is_a_vehicle_set() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mine.toml");
    let holdout = mvdata_schemas::VehicleSet::Holdout.resolve().unwrap();
    std::fs::write(&path, mvdata_schemas::catalogue::to_toml(&holdout)).unwrap();
    let out = mvcollect(&["vehicles", "--vehicle-set", path.to_str().unwrap()]);
    assert!(out.status.success());
    let table = String::from_utf8_lossy(&out.stdout);
    assert_eq!(table.lines().count(), 3, "{table}");
    assert!(table.contains("vehicle.micro.microlino"));
}

#[test]
fn unknown_sets_are_usage_errors() {
    let out = mvcollect(&["--vehicle-set", "bikes"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown vehicle set `bikes`"));
}
