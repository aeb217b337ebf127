//! `mvprep shards` on a real collection: splits, labels checked against the episodes by an
//! independent Python reader, the Python shard reader agreeing with the Rust one, normalised
//! physics, and byte-identical shards for any number of threads.

use std::path::Path;
use std::process::Command;

use mvdata_preprocess::shard::read_sample;
use mvdata_schemas::{PhysicsLayout, catalogue};
use mvdata_tests::{mvcollect, mvprep, python, stderr_of, workspace_root};
use serde_json::Value;

fn collect(dir: &Path) -> std::path::PathBuf {
    let ids = [
        "vehicle.lincoln.mkz_2017",
        "vehicle.carlamotors.firetruck",
        "vehicle.audi.tt",
        "vehicle.micro.microlino",
    ];
    let profiles: Vec<_> = catalogue()
        .iter()
        .filter(|p| ids.contains(&p.id.as_str()))
        .cloned()
        .collect();
    let vehicles = dir.join("vehicles.toml");
    std::fs::write(&vehicles, mvdata_schemas::catalogue::to_toml(&profiles)).unwrap();
    let out = dir.join("data");
    let (code, _, stderr) = mvcollect(&[
        "--vehicle-set",
        vehicles.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--routes",
        "1",
        "--route-length-m",
        "80",
        "--traffic",
        "30",
        "--seed",
        "2",
        "--quiet",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    out
}

/// `mvprep`'s exit code and stderr.
fn mvprep_code(args: &[&str]) -> (Option<i32>, String) {
    let out = mvprep(args);
    (out.status.code(), stderr_of(&out))
}

#[test]
fn shards_from_a_collection_read_the_same_in_python_and_rust() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path());
    let ds = dir.path().join("ds");
    let (code, stderr) = mvprep_code(&[
        "shards",
        data.to_str().unwrap(),
        "-o",
        ds.to_str().unwrap(),
        "--val-fraction",
        "0.4",
        "--jobs",
        "2",
        "--shard-size-mb",
        "0.25",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(ds.join("index.json")).unwrap()).unwrap();
    assert_eq!(index["format_version"], 1);
    let splits = &index["splits"];
    // The holdout vehicle goes to holdout; train vehicles to train or val, never both sides.
    assert_eq!(
        splits["holdout"]["vehicles"],
        serde_json::json!(["vehicle.micro.microlino"])
    );
    let mut train_side: Vec<String> = Vec::new();
    for split in ["train", "val"] {
        for v in splits[split]["vehicles"].as_array().unwrap() {
            train_side.push(v.as_str().unwrap().to_owned());
        }
    }
    train_side.sort();
    assert_eq!(
        train_side,
        [
            "vehicle.audi.tt",
            "vehicle.carlamotors.firetruck",
            "vehicle.lincoln.mkz_2017"
        ]
    );
    assert!(
        splits["train"]["shards"].as_array().unwrap().len() >= 2,
        "quarter-MiB shards roll over"
    );

    // The independent check: labels recomputed from the MCAP poses in Python.
    let report = Command::new(python())
        .arg(workspace_root().join("tests/python/check_shards.py"))
        .arg(&ds)
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let report: Value = serde_json::from_slice(&report.stdout).unwrap();
    let total: u64 = ["train", "val", "holdout"]
        .iter()
        .map(|s| splits[s]["samples"].as_u64().unwrap())
        .sum();
    assert_eq!(report["samples_checked"], total);
    assert!(
        report["max_waypoint_error_m"].as_f64().unwrap() < 1e-3,
        "{}",
        report["max_waypoint_error_m"]
    );

    let layout = PhysicsLayout::default();
    let bounds_min: Vec<f64> =
        serde_json::from_value(index["physics"]["bounds"]["min"].clone()).unwrap();
    let bounds_max: Vec<f64> =
        serde_json::from_value(index["physics"]["bounds"]["max"].clone()).unwrap();
    for split in ["train", "holdout"] {
        let py = &report["first"][split];
        let shard = &splits[split]["shards"][0];
        let rust = read_sample(
            &ds.join(shard["path"].as_str().unwrap()),
            &ds.join(shard["index_path"].as_str().unwrap()),
            0,
        )
        .unwrap();
        assert_eq!(py["episode"], rust.episode.as_str());
        assert_eq!(py["frame"], rust.frame);
        assert_eq!(py["jpeg_magic"], "ffd8");
        assert_eq!(py["shapes"]["lidar_bev"], serde_json::json!([2, 256, 256]));
        assert_eq!(py["dtypes"]["lidar_bev"], "uint8");
        assert_eq!(py["shapes"]["waypoints"], serde_json::json!([8, 2]));
        assert_eq!(py["dtypes"]["waypoints"], "float32");
        assert_eq!(py["shapes"]["physics"], serde_json::json!([layout.len()]));
        let as_f32 =
            |v: &Value| -> Vec<f32> { v.as_array().unwrap().iter().flatten_json().collect() };
        assert_eq!(as_f32(&py["waypoints"]), rust.waypoints.as_f32());
        assert_eq!(as_f32(&py["physics"]), rust.physics.as_f32());
        assert_eq!(py["command"], rust.command);
        assert_eq!(
            py["bev_sum"],
            rust.lidar_bev.data.iter().map(|b| *b as u64).sum::<u64>()
        );
        assert!(py["bev_sum"].as_u64().unwrap() > 1000);
        // Raw physics is the profile's vector; normalised = (raw - min) / (max - min), padding 0.
        let profile = catalogue().iter().find(|p| p.id == rust.vehicle).unwrap();
        let v = layout.vector(profile).unwrap();
        assert_eq!(
            rust.physics_raw.as_f32(),
            v.values.iter().map(|x| *x as f32).collect::<Vec<_>>()
        );
        assert_eq!(rust.physics_mask.data, v.mask);
        for (i, x) in rust.physics.as_f32().iter().enumerate() {
            if v.mask[i] == 0 {
                assert_eq!(*x, 0.0);
            } else if bounds_max[i] > bounds_min[i] {
                let expected = (v.values[i] - bounds_min[i]) / (bounds_max[i] - bounds_min[i]);
                assert!((*x as f64 - expected).abs() < 1e-5);
                if split == "train" {
                    assert!((0.0..=1.0).contains(x), "{}: {x}", layout.names()[i]);
                }
            }
        }
    }
    // The train bounds span the train vehicles: the firetruck's mass is the max.
    let mass = layout.names().iter().position(|n| n == "mass_kg").unwrap();
    assert_eq!(bounds_max[mass], 10000.0);
    assert_eq!(bounds_min[mass], 1400.0);
    // The Microlino (513 kg, a 1-gear car) is outside the train range: counted in the stats.
    let stats: Value =
        serde_json::from_str(&std::fs::read_to_string(ds.join("stats.json")).unwrap()).unwrap();
    assert!(
        stats["splits"]["holdout"]["physics_values_outside_0_1"]
            .as_u64()
            .unwrap()
            > 0
    );
    assert_eq!(stats["splits"]["train"]["physics_values_outside_0_1"], 0);
    assert!(
        stats["splits"]["train"]["per_vehicle"]["vehicle.lincoln.mkz_2017"]["samples"]
            .as_u64()
            .is_some()
            || stats["splits"]["val"]["per_vehicle"]["vehicle.lincoln.mkz_2017"]["samples"]
                .as_u64()
                .is_some()
    );

    // Same bytes with one thread.
    let ds1 = dir.path().join("ds1");
    let (code, stderr) = mvprep_code(&[
        "shards",
        data.to_str().unwrap(),
        "-o",
        ds1.to_str().unwrap(),
        "--val-fraction",
        "0.4",
        "--jobs",
        "1",
        "--shard-size-mb",
        "0.25",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(
        std::fs::read(ds.join("index.json")).unwrap(),
        std::fs::read(ds1.join("index.json")).unwrap()
    );

    // --max-frames caps every vehicle.
    let few = dir.path().join("few");
    let (code, _) = mvprep_code(&[
        "shards",
        data.to_str().unwrap(),
        "-o",
        few.to_str().unwrap(),
        "--val-fraction",
        "0",
        "--max-frames",
        "5",
    ]);
    assert_eq!(code, Some(0));
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(few.join("index.json")).unwrap()).unwrap();
    assert_eq!(index["splits"]["train"]["samples"], 15);
    assert_eq!(index["splits"]["holdout"]["samples"], 5);

    // A vehicle whose episodes would all go to val keeps one in train: with a val fraction
    // of 1, each train vehicle's one episode trains, and val is empty.
    let all_val = dir.path().join("all-val");
    let (code, stderr) = mvprep_code(&[
        "shards",
        data.to_str().unwrap(),
        "-o",
        all_val.to_str().unwrap(),
        "--val-fraction",
        "1",
        "--max-frames",
        "5",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let index: Value =
        serde_json::from_str(&std::fs::read_to_string(all_val.join("index.json")).unwrap())
            .unwrap();
    assert_eq!(index["splits"]["train"]["samples"], 15);
    assert_eq!(index["splits"]["val"]["samples"].as_u64().unwrap_or(0), 0);

    // The share of standing samples is in stats.json (thinning is tested on the fixture, whose
    // wait is known); its bound is checked at the command line.
    for split in ["train", "val", "holdout"] {
        let share = stats["splits"][split]["all"]["standing_share"]
            .as_f64()
            .unwrap();
        assert!((0.0..=1.0).contains(&share), "{split}: {share}");
    }
    let (code, stderr) = mvprep_code(&[
        "shards",
        data.to_str().unwrap(),
        "-o",
        dir.path().join("bad").to_str().unwrap(),
        "--max-standing-share",
        "1.5",
    ]);
    assert_eq!(code, Some(2));
    assert!(
        stderr.contains("1.5 is not a share between 0 and 1"),
        "{stderr}"
    );
}

trait FlattenJson<'a> {
    fn flatten_json(self) -> Box<dyn Iterator<Item = f32> + 'a>;
}

impl<'a, I: Iterator<Item = &'a Value> + 'a> FlattenJson<'a> for I {
    fn flatten_json(self) -> Box<dyn Iterator<Item = f32> + 'a> {
        Box::new(self.flat_map(|v| -> Box<dyn Iterator<Item = f32>> {
            match v.as_array() {
                Some(a) => a.iter().flatten_json(),
                None => Box::new(std::iter::once(v.as_f64().unwrap() as f32)),
            }
        }))
    }
}
