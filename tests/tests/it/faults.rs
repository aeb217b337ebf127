//! Faults a long collection must survive: Ctrl-C (SIGINT) stops cleanly and --resume completes
//! to the same bytes; a write failure (file-size limit, as a full disk) fails only the episode
//! being written, with a clear error, and loses nothing recorded before.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use mvdata_tests::{
    binary, episode_hashes, manifest, mvcollect, partial_files, sha256_file, short_world,
    vehicle_file,
};
use serde_json::Value;

fn manifest_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("manifest.jsonl")).map_or(0, |t| t.lines().count())
}

#[test]
fn sigint_stops_cleanly_and_resume_gives_the_uninterrupted_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = vehicle_file(
        dir.path(),
        "v.toml",
        &[
            "vehicle.lincoln.mkz_2017",
            "vehicle.audi.a2",
            "vehicle.carlamotors.firetruck",
        ],
    );
    let reference = dir.path().join("reference");
    let mut args = vec![
        "--vehicle-set",
        vehicles.as_str(),
        "--out",
        reference.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    args.extend(short_world("8"));
    assert_eq!(mvcollect(&args).0, Some(0));

    let out = dir.path().join("interrupted");
    let mut args = vec![
        "--vehicle-set",
        vehicles.as_str(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    args.extend(short_world("8"));
    let mut child = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(&args)
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    while manifest_lines(&out) < 1 {
        assert!(Instant::now() < deadline, "no episode finished");
        std::thread::sleep(Duration::from_millis(20));
    }
    // SIGINT to mvcollect alone (as `kill -INT`; a terminal's Ctrl-C would reach the workers too).
    let sent = Instant::now();
    Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert!(
        sent.elapsed() < Duration::from_secs(5),
        "took {:?} to stop",
        sent.elapsed()
    );
    assert_eq!(status.code(), Some(130));
    let finished = manifest_lines(&out);
    assert!(
        (1..3).contains(&finished),
        "{finished} episodes finished before the interrupt"
    );
    // Every finished episode is intact; nothing half-written is left.
    for (episode, sha) in episode_hashes(&out) {
        assert_eq!(episode_hashes(&reference)[&episode], sha);
    }
    let leftovers = partial_files(&out);
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let mut args = vec![
        "--vehicle-set",
        vehicles.as_str(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
        "--resume",
    ];
    args.extend(short_world("8"));
    let (code, _, stderr) = mvcollect(&args);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(episode_hashes(&out), episode_hashes(&reference));
}

#[test]
fn a_write_failure_fails_only_the_episode_being_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("data");
    let first = vehicle_file(
        dir.path(),
        "first.toml",
        &["vehicle.lincoln.mkz_2017", "vehicle.audi.a2"],
    );
    let mut args = vec![
        "--vehicle-set",
        first.as_str(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ];
    args.extend(short_world("8"));
    assert_eq!(mvcollect(&args).0, Some(0));
    let before = episode_hashes(&out);

    // The same collection extended by a third vehicle, resumed under a 4 MiB file-size limit
    // (the way a full disk fails a write). The signal is ignored, so writes fail with EFBIG
    // instead of killing the worker.
    let more = vehicle_file(
        dir.path(),
        "more.toml",
        &[
            "vehicle.lincoln.mkz_2017",
            "vehicle.audi.a2",
            "vehicle.tesla.model3",
        ],
    );
    let exe = binary("mvdata-collector", "mvcollect");
    let script = format!(
        "ulimit -f 4096; trap '' XFSZ; exec '{}' --vehicle-set '{}' --out '{}' --jobs 2 --resume --retries 1 {}",
        exe.display(),
        more,
        out.display(),
        short_world("8").join(" ")
    );
    let result = Command::new("bash").args(["-c", &script]).output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(3), "{stderr}");
    let manifest: Vec<Value> = manifest(&out);
    assert_eq!(manifest.len(), 3);
    let failed = &manifest[2];
    assert_eq!(failed["vehicle"], "vehicle.tesla.model3");
    assert_eq!(failed["status"], "failed");
    let error = failed["error"].as_str().unwrap();
    assert!(
        error.contains("File too large") && error.contains(".mcap.") && error.contains(".partial"),
        "{error}"
    );
    // Nothing that looks complete, nothing half-written, and the earlier episodes intact.
    assert!(!out.join(failed["path"].as_str().unwrap()).exists());
    let leftovers = partial_files(&out);
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let after = episode_hashes(&out);
    for (episode, sha) in before {
        assert_eq!(after[&episode], sha);
        let (_, actual) = sha256_file(&out.join("episodes").join(format!("{episode}.mcap")));
        assert_eq!(actual, sha, "{episode} changed on disk");
    }
}

#[test]
fn a_worker_killed_mid_episode_is_retried_and_the_run_finishes() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = vehicle_file(
        dir.path(),
        "v.toml",
        &["vehicle.lincoln.mkz_2017", "vehicle.audi.a2"],
    );
    let out = dir.path().join("data");
    let mut args = vec![
        "--vehicle-set",
        vehicles.as_str(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ];
    args.extend(short_world("8"));
    let mut child = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(&args)
        .spawn()
        .unwrap();
    // The first worker, once it has started writing its episode.
    let deadline = Instant::now() + Duration::from_secs(120);
    let worker = loop {
        assert!(Instant::now() < deadline, "no worker appeared");
        let partial_exists = std::fs::read_dir(out.join("episodes"))
            .map(|d| {
                d.flatten()
                    .any(|e| e.path().to_string_lossy().ends_with(".partial"))
            })
            .unwrap_or(false);
        let workers = Command::new("pgrep")
            .args(["-P", &child.id().to_string()])
            .output()
            .unwrap();
        let pid = String::from_utf8_lossy(&workers.stdout)
            .lines()
            .next()
            .map(str::to_owned);
        if let (true, Some(pid)) = (partial_exists, pid) {
            break pid;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Command::new("kill")
        .args(["-KILL", &worker])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(
        status.code(),
        Some(0),
        "the run goes on and every episode is recorded"
    );
    let manifest: Vec<Value> = manifest(&out);
    assert_eq!(manifest.len(), 2);
    assert_eq!(
        manifest[0]["attempts"], 2,
        "the killed episode was retried: {}",
        manifest[0]
    );
    for entry in &manifest {
        assert!(
            matches!(entry["status"].as_str(), Some("clean" | "infraction")),
            "{entry}"
        );
        let (_, sha) = sha256_file(&out.join(entry["path"].as_str().unwrap()));
        assert_eq!(entry["sha256"], sha.as_str());
    }
    let leftovers = partial_files(&out);
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
