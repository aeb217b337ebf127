//! `mvprep rerun`: an episode and dataset samples written as `.rrd` files and read back with
//! the official Rerun SDK of the same version (rerun-sdk), compared with their sources read by
//! independent readers (tests/python/check_rrd.py). Built with the `rerun` feature only.

use std::path::Path;
use std::process::Command;

use mvdata_tests::{collect_short, manifest, mvprep, python, workspace_root};
use serde_json::Value;

fn check_rrd(args: &[&std::ffi::OsStr]) -> Value {
    let out = Command::new(python())
        .arg(workspace_root().join("tests/python/check_rrd.py"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "check_rrd.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn collect(dir: &Path) -> std::path::PathBuf {
    collect_short(dir, &["vehicle.audi.tt"], "8")
}

#[test]
fn episodes_and_samples_read_back_with_the_rerun_sdk() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path());
    let entry = &manifest(&data)[0];
    let episode = data.join(entry["path"].as_str().unwrap());

    // An episode: one row per recorded frame and step, the recorded JPEGs, the BEV grid.
    let rrd = dir.path().join("episode.rrd");
    let out = mvprep(&[
        "rerun".as_ref(),
        episode.as_os_str(),
        "-o".as_ref(),
        rrd.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        rrd.to_str().unwrap()
    );
    let report = check_rrd(&["episode".as_ref(), rrd.as_os_str(), episode.as_os_str()]);
    assert_eq!(report["frames"], entry["frames"]);
    assert!(report["steps"].as_u64().unwrap() >= 5 * (entry["frames"].as_u64().unwrap() - 1));
    assert!(report["lanes"].as_u64().unwrap() > 10);
    // The layout: 13 views (camera, depth, semantics, world, BEV LiDAR, BEV labels, 4 plots,
    // 3 documents).
    assert_eq!(report["views"], 13);
    for path in [
        "/camera/rgb",
        "/bev/grid",
        "/world/ego/lidar",
        "/plots/speed/speed_mps",
    ] {
        assert!(
            report["entities"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e == path),
            "{path} missing: {report}"
        );
    }

    // Samples of a dataset made from the same episode.
    let ds = dir.path().join("ds");
    let out = mvprep(&[
        "shards".as_ref(),
        data.as_os_str(),
        "-o".as_ref(),
        ds.as_os_str(),
        "--val-fraction".as_ref(),
        "0".as_ref(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rrd = dir.path().join("samples.rrd");
    let out = mvprep(&[
        "rerun".as_ref(),
        ds.as_os_str(),
        "--sample".as_ref(),
        "2..6".as_ref(),
        "-o".as_ref(),
        rrd.as_os_str(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = check_rrd(&[
        "samples".as_ref(),
        rrd.as_os_str(),
        ds.as_os_str(),
        "train".as_ref(),
        "2".as_ref(),
        "4".as_ref(),
    ]);
    assert_eq!(report["samples"], 4);
    assert_eq!(report["dimensions"], 45);
    assert_eq!(report["views"], 8);

    // A sample past the end is an error naming the dataset; nothing is written.
    let rrd = dir.path().join("none.rrd");
    let out = mvprep(&[
        "rerun".as_ref(),
        ds.as_os_str(),
        "--sample".as_ref(),
        "100000".as_ref(),
        "-o".as_ref(),
        rrd.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("index.json") && stderr.contains("no sample 100000"),
        "{stderr}"
    );
    assert!(!rrd.exists());
}

#[test]
fn a_truncated_episode_is_named_and_leaves_no_rrd() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect(dir.path());
    let episode = data.join(manifest(&data)[0]["path"].as_str().unwrap());
    let bytes = std::fs::read(&episode).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let rrd = dir.path().join("cut.rrd");
    let out = mvprep(&[
        "rerun".as_ref(),
        cut.as_os_str(),
        "-o".as_ref(),
        rrd.as_os_str(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cut.mcap"), "{stderr}");
    assert!(!rrd.exists());
    let leftovers: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("cut.rrd"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
