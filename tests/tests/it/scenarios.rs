//! Scenario events: every kind occurs across a seeded run of the expert, and a recorded
//! episode carries its events on `/scenario/events` (read with the official MCAP readers),
//! the same as evaluation drives them, with the stepping-out pedestrian in `/scene/actors`.

use std::collections::BTreeSet;
use std::process::Command;

use mvdata_tests::{binary, python, workspace_root};
use serde_json::Value;

const KINDS: [&str; 4] = [
    "hard_braking",
    "cut_in",
    "red_light_runner",
    "pedestrian_stepping_out",
];

fn mvcollect(args: &[&str]) -> Vec<u8> {
    let out = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(args)
        .env("MVDATA_SKIP_MVPREP", "1")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "mvcollect {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The kind and start time of each event in a JSON list of them.
fn kinds_and_times(events: &Value) -> Vec<(String, f64)> {
    events
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let kind = s["kind"].as_str().unwrap().to_owned();
            (kind, s["time_s"].as_f64().unwrap())
        })
        .collect()
}

#[test]
fn every_scenario_kind_occurs_across_a_seeded_run_and_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    let cache = cache.to_str().unwrap();
    // Eight routes of a car at 8 events a minute, in traffic as dense as the benchmark's.
    let episodes: Vec<Value> = serde_json::from_slice(&mvcollect(&[
        "evaluate",
        "--json",
        "--vehicle-set",
        "ids:vehicle.mini.cooper_s",
        "--routes",
        "8",
        "--traffic",
        "150",
        "--scenario-rate",
        "8",
        "--town-cache",
        cache,
    ]))
    .unwrap();
    let mut kinds = BTreeSet::new();
    for e in &episodes {
        for s in e["scenarios"].as_array().unwrap() {
            println!("seed {}: {s}", e["seed"]);
            kinds.insert(s["kind"].as_str().unwrap().to_owned());
            let actor = s["actor_id"].as_str().unwrap();
            if s["kind"] == "pedestrian_stepping_out" {
                assert!(actor.starts_with("scenario.ped."), "{actor}");
            } else {
                assert!(actor.starts_with("bg."), "{actor}");
            }
        }
    }
    assert_eq!(kinds, KINDS.iter().map(|k| k.to_string()).collect());

    // The first route with a stepping-out pedestrian recorded: the same events at the same
    // times, on their own topic, and that pedestrian in the scene.
    let route = episodes
        .iter()
        .find(|e| {
            kinds_and_times(&e["scenarios"])
                .iter()
                .any(|(k, _)| k == "pedestrian_stepping_out")
        })
        .expect("a route with a pedestrian stepping out");
    let expected = kinds_and_times(&route["scenarios"]);
    let seed = route["seed"].to_string();
    let out = dir.path().join("data");
    mvcollect(&[
        "--vehicle-set",
        "ids:vehicle.mini.cooper_s",
        "--routes",
        "1",
        "--seed",
        &seed,
        "--traffic",
        "150",
        "--scenario-rate",
        "8",
        "--no-augmented-camera",
        "--quiet",
        "--town-cache",
        cache,
        "--out",
        out.to_str().unwrap(),
    ]);
    let report = Command::new(python())
        .arg(workspace_root().join("tests/python/read_episodes.py"))
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let report: Value = serde_json::from_slice(&report.stdout).unwrap();
    let (_, episode) = report.as_object().unwrap().iter().next().unwrap();
    let recorded = kinds_and_times(&episode["scenario_events"]);
    assert_eq!(recorded, expected);
    let ids = episode["pedestrian_ids"].as_array().unwrap();
    assert!(ids.contains(&Value::from("scenario.ped.0")), "{ids:?}");
}
