//! Errors print their cause once: the binaries print an error's chain (`{e:#}`), so no message
//! repeats the cause it also returns from `source()` (docs/ARCHITECTURE.md, "Errors").

use std::process::Command;

/// mvcollect's exit code and stderr.
fn mvcollect(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mvcollect"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The one `error:` line of `stderr`, checked to hold `path` and `cause` exactly once each.
fn assert_once(stderr: &str, path: &str, cause: &str) {
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "one error line expected:\n{stderr}");
    assert_eq!(errors[0].matches(cause).count(), 1, "{stderr}");
    assert!(errors[0].contains(path), "{stderr}");
}

#[test]
fn a_town_cache_inside_a_file_prints_the_os_reason_once() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("file");
    std::fs::write(&file, "not a directory").unwrap();
    let cache = file.join("sub");
    let out = dir.path().join("out");
    let (code, stderr) = mvcollect(&[
        "--town-cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--vehicle-set",
        "holdout",
        "--routes",
        "1",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_once(&stderr, cache.to_str().unwrap(), "Not a directory");
}

#[test]
fn a_vehicle_file_in_a_missing_directory_prints_the_os_reason_once() {
    let path = "/no/such/dir/cars.toml";
    let (code, stderr) = mvcollect(&["vehicles", "--check", path]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_once(&stderr, path, "No such file or directory");
    let (code, stderr) = mvcollect(&["vehicles", "--vehicle-set", path]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_once(&stderr, path, "No such file or directory");
    assert_eq!(stderr.matches(path).count(), 1, "the path once: {stderr}");
}

/// A net no car can drive (SUMO's rail demo): the expert's evaluation refuses it once, naming
/// the net and why, before any episode runs (not a failed episode per route).
#[test]
fn a_net_without_a_route_for_the_vehicle_is_one_error_before_any_episode() {
    let net = mvdata_tests::sumo_home().join("tools/game/rail/net.net.xml");
    assert!(net.is_file(), "{} is not in SUMO's package", net.display());
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr) = mvcollect(&[
        "evaluate",
        "--net",
        net.to_str().unwrap(),
        "--town-cache",
        dir.path().to_str().unwrap(),
        "--vehicle-set",
        "ids:vehicle.lincoln.mkz_2017",
        "--routes",
        "2",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert_once(&stderr, net.to_str().unwrap(), "no through-edges");
    assert!(!stderr.contains("[1/2]"), "an episode ran: {stderr}");
}

/// A traffic radius inside what the sensors read is refused by the parser, naming the option,
/// the value and what is expected, before anything runs.
#[test]
fn a_traffic_radius_inside_the_sensors_view_is_one_error() {
    for (value, expected) in [
        ("120", "at least 150 m"),
        ("-5", "at least 150 m"),
        ("wide", "not a number of metres"),
    ] {
        let (code, stderr) = mvcollect(&["evaluate", &format!("--traffic-radius-m={value}")]);
        assert_eq!(code, Some(2), "{stderr}");
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
        assert_eq!(errors.len(), 1, "one error line expected:\n{stderr}");
        for part in ["--traffic-radius-m", value, expected] {
            assert!(errors[0].contains(part), "{part}: {stderr}");
        }
    }
}
