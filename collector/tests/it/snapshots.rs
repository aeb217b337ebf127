//! Snapshots of what users read: every `--help` of `mvcollect` and the summary tables of a
//! collection, an expert evaluation and a policy evaluation. A change to any of them shows in
//! review as a change to `tests/snapshots/`; `MVDATA_UPDATE_SNAPSHOTS=1 cargo test` rewrites
//! them.

use std::path::{Path, PathBuf};

use mvdata_collector::collect::manifest::ManifestEntry;
use mvdata_collector::episode::EpisodeSummary;
use mvdata_collector::policy::worker::PolicyResult;
use mvdata_tests::{check_snapshot, help_of, subcommands};

fn snapshots() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots")
}

fn help(args: &[&str]) -> String {
    help_of(Path::new(env!("CARGO_BIN_EXE_mvcollect")), args)
}

#[test]
fn every_help_text_is_as_reviewed() {
    let top = help(&[]);
    let commands = subcommands(&top);
    assert!(
        commands.len() >= 7 && commands.iter().any(|c| c == "evaluate"),
        "{commands:?}"
    );
    check_snapshot(&snapshots(), "mvcollect", &top);
    for command in &commands {
        check_snapshot(
            &snapshots(),
            &format!("mvcollect-{command}"),
            &help(&[command]),
        );
    }
}

fn entry(vehicle: &str, status: &str, frames: u64, rc: f64, ip: f64) -> ManifestEntry {
    serde_json::from_value(serde_json::json!({
        "episode": format!("{vehicle}__grid__route000__seed1"),
        "path": format!("episodes/{vehicle}.mcap"),
        "vehicle": vehicle, "town": "grid4x4", "route_index": 0, "seed": 1,
        "status": status, "frames": frames, "route_completion": rc,
        "infraction_penalty": ip, "driving_score": rc * ip,
        "sha256": "", "bytes": 0, "attempts": 1,
    }))
    .unwrap()
}

fn summary(vehicle: &str, end: &str, rc: f64, ip: f64, infractions: &[&str]) -> EpisodeSummary {
    let infractions: Vec<serde_json::Value> = infractions
        .iter()
        .map(|kind| {
            serde_json::json!({"kind": kind, "time_s": 12.5, "position": {"x": 1.0, "y": 2.0}, "other": "bg.3"})
        })
        .collect();
    serde_json::from_value(serde_json::json!({
        "vehicle": vehicle, "seed": 1, "end": end, "steps": 600, "time_s": 30.0,
        "route_length_m": 200.0, "left_turns": 1, "right_turns": 1,
        "scores": {"route_completion": rc, "infraction_penalty": ip,
                   "driving_score": rc * ip, "outside_lane_pct": 0.0},
        "infractions": infractions,
    }))
    .unwrap()
}

#[test]
fn the_summary_tables_are_as_reviewed() {
    let entries = [
        entry("vehicle.audi.tt", "clean", 40, 100.0, 1.0),
        entry(
            "vehicle.carlamotors.firetruck",
            "infraction",
            38,
            100.0,
            0.6,
        ),
        entry("vehicle.audi.tt", "failed", 0, 0.0, 0.0),
    ];
    let mut collected = Vec::new();
    mvdata_collector::collect::scheduler::write_table(&mut collected, &entries).unwrap();
    check_snapshot(
        &snapshots(),
        "table-collect",
        &String::from_utf8(collected).unwrap(),
    );

    let summaries = [
        summary("vehicle.audi.tt", "completed", 100.0, 1.0, &[]),
        summary(
            "vehicle.carlamotors.firetruck",
            "blocked",
            42.0,
            0.6,
            &["collision_vehicle", "blocked"],
        ),
    ];
    let mut evaluated = Vec::new();
    mvdata_collector::evaluation::write_table(&mut evaluated, &summaries).unwrap();
    check_snapshot(
        &snapshots(),
        "table-evaluate",
        &String::from_utf8(evaluated).unwrap(),
    );

    let results: Vec<PolicyResult> = summaries
        .iter()
        .enumerate()
        .map(|(index, s)| PolicyResult {
            index,
            episode: format!("{}__route000", s.vehicle),
            vehicle: s.vehicle.clone(),
            route_index: 0,
            seed: 1,
            summary: Some(s.clone()),
            error: None,
            recorded: None,
        })
        .chain([PolicyResult {
            index: 2,
            episode: "vehicle.audi.tt__route001".into(),
            vehicle: "vehicle.audi.tt".into(),
            route_index: 1,
            seed: 2,
            summary: None,
            error: Some("the policy did not answer within 30 s".into()),
            recorded: None,
        }])
        .collect();
    let mut policy = Vec::new();
    mvdata_collector::policy::report::write_table(&mut policy, &results).unwrap();
    check_snapshot(
        &snapshots(),
        "table-policy",
        &String::from_utf8(policy).unwrap(),
    );
}
