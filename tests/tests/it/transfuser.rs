//! `mvprep export --format transfuser`: the TransFuser++ layout checked with the readers that
//! code uses (laspy, PIL, gzip + json, in tests/python/check_transfuser.py) against the
//! episodes and the shard labels; byte-identical for any number of threads; bad episodes
//! skipped and named.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use mvdata_tests::{collect_short_with, manifest, mvprep, python, sha256_file, workspace_root};
use serde_json::Value;

fn collect(dir: &Path, extra: &[&str]) -> std::path::PathBuf {
    collect_short_with(
        dir,
        &["vehicle.mini.cooper_s", "vehicle.carlamotors.firetruck"],
        "6",
        extra,
    )
}

/// Every file under `root` with its SHA-256.
fn tree(root: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        for entry in std::fs::read_dir(dir).unwrap().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                out.insert(rel, sha256_file(&path).1);
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

#[test]
fn the_export_reads_with_their_readers_and_matches_the_shard_labels() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path(), &[]);
    let (d, x) = (data.to_str().unwrap(), dir.path());
    let tf = x.join("tf");
    let out = mvprep(&[
        "export",
        d,
        "-o",
        tf.to_str().unwrap(),
        "--format",
        "transfuser",
        "--jobs",
        "2",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["routes"].as_array().unwrap().len(), 2);
    let ds = x.join("ds");
    let out = mvprep(&[
        "shards",
        d,
        "-o",
        ds.to_str().unwrap(),
        "--val-fraction",
        "0",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let check = Command::new(python())
        .arg(workspace_root().join("tests/python/check_transfuser.py"))
        .args([&tf, &data, &ds])
        .output()
        .unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let checked: Value = serde_json::from_slice(&check.stdout).unwrap();
    for entry in manifest(&data) {
        let r = &checked["routes"][entry["episode"].as_str().unwrap()];
        assert_eq!(r["frames"], entry["frames"], "{r}");
        // The augmented camera moved in every frame.
        assert_eq!(r["shifted_frames"], entry["frames"], "{r}");
        // Every shard sample: frames from 2.5 s (10 frames) on whose 8-waypoint horizon fits.
        assert_eq!(
            r["waypoints_compared"].as_u64().unwrap(),
            entry["frames"].as_u64().unwrap() - 18,
            "{r}"
        );
        assert!(r["max_waypoint_error_m"].as_f64().unwrap() < 1e-4, "{r}");
        assert!(
            r["max_lidar_error_m"].as_f64().unwrap() <= 5e-4 + 1e-9,
            "{r}"
        );
        assert_eq!(r["score_composed"], 100.0);
        assert_eq!(r["status"], "Completed");
    }
    assert_eq!(
        checked["vehicles"],
        serde_json::json!(["vehicle.carlamotors.firetruck", "vehicle.mini.cooper_s"])
    );
    // carla_garage's default walk: one sub root per vehicle and town, every frame from the
    // 11th whose 8 future measurements exist, speed classes 0-3 (the script asserts each).
    let loader = &checked["loader"];
    eprintln!("their loader's view: {loader}");
    assert_eq!(loader["sub_roots"], 2);
    let frames: u64 = manifest(&data)
        .iter()
        .map(|e| e["frames"].as_u64().unwrap() - 19)
        .sum();
    assert_eq!(loader["samples"].as_u64().unwrap(), frames);
    let classes: Vec<u64> = loader["speed_classes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_u64().unwrap())
        .collect();
    assert_eq!(classes.iter().sum::<u64>(), frames, "{classes:?}");

    // One thread gives the same bytes, file for file.
    let tf1 = x.join("tf1");
    let out = mvprep(&["export", d, "-o", tf1.to_str().unwrap(), "--jobs", "1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (a, b) = (tree(&tf), tree(&tf1));
    assert!(a.len() > 6 * 2 * 10, "{} files", a.len());
    assert_eq!(a, b);
}

#[test]
fn a_corrupt_episode_is_skipped_and_named_or_fatal_with_strict() {
    let dir = tempfile::tempdir().unwrap();
    // Without the augmented camera (its stand-ins are checked below).
    let data = collect(dir.path(), &["--no-augmented-camera"]);
    let entries = manifest(&data);
    let bad = data.join(entries[0]["path"].as_str().unwrap());
    let bytes = std::fs::read(&bad).unwrap();
    std::fs::write(&bad, &bytes[..bytes.len() / 3]).unwrap();
    let (d, x) = (data.to_str().unwrap(), dir.path());

    let tf = x.join("tf");
    let out = mvprep(&["export", d, "-o", tf.to_str().unwrap(), "--json"]);
    assert_eq!(
        out.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["routes"].as_array().unwrap().len(), 1);
    let skipped = report["skipped"][0]["error"].as_str().unwrap();
    assert!(
        skipped.contains(bad.file_name().unwrap().to_str().unwrap()),
        "{skipped}"
    );
    // The corrupt episode's vehicle has no folder; the other vehicle's route is whole.
    let bad_vehicle = entries[0]["vehicle"].as_str().unwrap();
    assert!(!tf.join(bad_vehicle).exists());
    // The root holds only vehicle folders (carla_garage walks every entry as one).
    let roots: Vec<_> = std::fs::read_dir(&tf).unwrap().flatten().collect();
    assert_eq!(roots.len(), 1, "{roots:?}");
    assert!(roots[0].path().is_dir());
    let good = &report["routes"][0];
    let vehicle: Value = serde_json::from_str(
        &std::fs::read_to_string(tf.join(good["path"].as_str().unwrap()).join("vehicle.json"))
            .unwrap(),
    )
    .unwrap();
    assert_eq!(vehicle["id"], good["vehicle"]);
    assert_ne!(vehicle["id"], bad_vehicle);
    // Recorded without the augmented camera: the front camera's image stands in, unshifted.
    let route = tf.join(good["path"].as_str().unwrap());
    for (sub, ext) in [("rgb", "jpg"), ("bev_semantics", "png")] {
        assert_eq!(
            std::fs::read(route.join(sub).join(format!("0003.{ext}"))).unwrap(),
            std::fs::read(
                route
                    .join(format!("{sub}_augmented"))
                    .join(format!("0003.{ext}"))
            )
            .unwrap()
        );
    }

    let strict = x.join("strict");
    let out = mvprep(&["export", d, "-o", strict.to_str().unwrap(), "--strict"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(!strict.exists(), "no half export is left");
    let leftovers: Vec<_> = std::fs::read_dir(x)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".partial"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
