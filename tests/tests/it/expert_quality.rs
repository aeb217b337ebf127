//! Expert quality over the whole catalogue: three seeded routes with traffic per vehicle,
//! driven by `mvcollect evaluate` in two worker processes (libsumo is one per process).

use std::process::{Command, Stdio};

use mvdata_schemas::{Role, catalogue};
use mvdata_tests::binary;
use serde_json::Value;

const ROUTES: usize = 3;

#[test]
fn expert_drives_every_catalogue_vehicle_cleanly() {
    let exe = binary("mvdata-collector", "mvcollect");
    let dir = tempfile::tempdir().unwrap();
    let all = catalogue();
    let halves = [&all[..15], &all[15..]];
    let children: Vec<_> = halves
        .iter()
        .enumerate()
        .map(|(i, half)| {
            let file = dir.path().join(format!("half{i}.toml"));
            std::fs::write(&file, mvdata_schemas::catalogue::to_toml(half)).unwrap();
            Command::new(&exe)
                .args([
                    "evaluate",
                    "--json",
                    "--routes",
                    &ROUTES.to_string(),
                    "--route-length-m",
                    "300",
                ])
                .args(["--traffic", "100", "--seed", "0", "--vehicle-set"])
                .arg(&file)
                .arg("--town-cache")
                .arg(dir.path())
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut episodes: Vec<Value> = Vec::new();
    for child in children {
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let part: Vec<Value> = serde_json::from_slice(&out.stdout).unwrap();
        episodes.extend(part);
    }
    assert_eq!(episodes.len(), all.len() * ROUTES);

    let mut train = (0, 0);
    println!("| vehicle | route | end | RC | IP | DS | infractions |");
    for e in &episodes {
        let id = e["vehicle"].as_str().unwrap();
        let profile = all.iter().find(|p| p.id == id).unwrap();
        let ds = e["scores"]["driving_score"].as_f64().unwrap();
        println!(
            "| {id} | {} | {} | {:.1} | {:.3} | {ds:.1} | {} |",
            e["seed"],
            e["end"],
            e["scores"]["route_completion"],
            e["scores"]["infraction_penalty"],
            e["infractions"]
        );
        // Every vehicle, the holdout truck and tiny car included, completes its routes.
        assert_eq!(
            e["end"], "completed",
            "{id} seed {}: {}",
            e["seed"], e["infractions"]
        );
        if profile.role == Role::Train {
            train.1 += 1;
            if ds >= 100.0 - 1e-9 {
                train.0 += 1;
            }
        }
    }
    let clean_share = train.0 as f64 / train.1 as f64;
    println!(
        "train episodes clean: {} of {} ({:.1} %)",
        train.0,
        train.1,
        100.0 * clean_share
    );
    assert!(clean_share >= 0.95, "{clean_share}");

    // The physics shows in the driving: on the same routes and traffic, the firetruck (weak
    // brakes, so a low cruise speed) takes longer than the MKZ on every route.
    let time = |id: &str, seed: u64| {
        episodes
            .iter()
            .find(|e| e["vehicle"] == id && e["seed"] == seed)
            .map(|e| e["time_s"].as_f64().unwrap())
            .unwrap()
    };
    for seed in 0..ROUTES as u64 {
        assert!(
            time("vehicle.carlamotors.firetruck", seed) > time("vehicle.lincoln.mkz_2017", seed),
            "route {seed}"
        );
    }
}
