//! `mvcollect evaluate --policy`: learned-policy processes drive vehicles through the fixed
//! waypoint controller, are scored, recorded, and fail one episode at a time.

use std::path::Path;
use std::process::Command;

use mvdata_tests::{
    binary, episode_hashes, mvcollect, python, succeed, torch_python, vehicle_file, workspace_root,
};

fn policy_command(script: &Path, args: &[&str]) -> String {
    let mut command = format!("'{}' '{}'", python().display(), script.display());
    for a in args {
        command.push_str(&format!(" '{a}'"));
    }
    command
}

fn route_policy() -> String {
    policy_command(
        &workspace_root().join("python/examples/route_policy.py"),
        &["--speed-mps", "5"],
    )
}

fn test_policy(name: &str) -> std::path::PathBuf {
    workspace_root().join("tests/python/policies").join(name)
}

/// World options of these tests: one 80 m route, light traffic.
const WORLD: [&str; 8] = [
    "--routes",
    "1",
    "--route-length-m",
    "80",
    "--traffic",
    "10",
    "--seed",
    "3",
];

/// What `tests/python/read_episodes.py` (the official MCAP readers) finds in a recorded
/// evaluation's episodes, by episode.
fn read_episodes(recorded: &Path) -> serde_json::Value {
    let out = succeed(
        Command::new(python())
            .arg(workspace_root().join("tests/python/read_episodes.py"))
            .arg(recorded),
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn evaluate(
    vehicles: &str,
    cache: &Path,
    policy: &str,
    extra: &[&str],
) -> (Option<i32>, String, String) {
    let cache = cache.to_string_lossy().into_owned();
    let mut args = vec![
        "evaluate",
        "--vehicle-set",
        vehicles,
        "--town-cache",
        cache.as_str(),
        "--policy",
        policy,
    ];
    args.extend(WORLD);
    args.extend(extra);
    mvcollect(&args)
}

#[test]
fn a_route_following_policy_completes_its_routes_and_sees_what_the_shards_hold() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    // A car and the firetruck (12 t, 10 m): the same fixed controller drives both.
    let vehicles = vehicle_file(
        dir.path(),
        "vehicles.toml",
        &["vehicle.lincoln.mkz_2017", "vehicle.carlamotors.firetruck"],
    );
    let first = dir.path().join("first");
    let (code, table, stderr) = evaluate(
        &vehicles,
        &cache,
        &route_policy(),
        &["--record", first.to_str().unwrap(), "--jobs", "2"],
    );
    assert_eq!(code, Some(0), "{stderr}");
    // The table: both vehicles complete their route (a 5 m/s route follower on an 80 m route
    // with light traffic), none failed.
    for vehicle in ["vehicle.lincoln.mkz_2017", "vehicle.carlamotors.firetruck"] {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {vehicle} |")))
            .unwrap_or_else(|| panic!("no row for {vehicle} in\n{table}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        assert_eq!(cells[2], "1", "episodes: {row}");
        assert_eq!(cells[3], "0", "failed: {row}");
        assert_eq!(cells[5], "100.0", "RC: {row}");
        assert_eq!(cells[8], "1", "completed: {row}");
    }
    assert!(table.contains("0 failed"), "{table}");
    assert!(stderr.contains("[2/2]"), "progress: {stderr}");

    // The recorded episodes make shards like collected ones.
    let shards = dir.path().join("shards");
    succeed(
        Command::new(binary("mvdata-preprocess", "mvprep"))
            .args([
                "shards",
                first.to_str().unwrap(),
                "-o",
                shards.to_str().unwrap(),
            ])
            .args(["--val-fraction", "0.5", "--jobs", "1"]),
    );

    // Again with the dataset's normalisation, one worker, dumping what the policy saw.
    let second = dir.path().join("second");
    let dump = dir.path().join("observations.msgpack");
    let (code, json, stderr) = evaluate(
        &vehicles,
        &cache,
        &policy_command(&test_policy("dump_policy.py"), &[dump.to_str().unwrap()]),
        &[
            "--record",
            second.to_str().unwrap(),
            "--shards",
            shards.to_str().unwrap(),
            "--json",
        ],
    );
    assert_eq!(code, Some(0), "{stderr}");
    let results: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    assert_eq!(results.len(), 2);
    for r in &results {
        assert_eq!(r["summary"]["end"], "completed", "{r}");
        assert!(r["error"].is_null());
    }
    // Same policy outputs and seed: the same files, whatever the number of workers.
    let (a, b) = (episode_hashes(&first), episode_hashes(&second));
    assert_eq!(a.len(), 2);
    assert_eq!(a, b, "episodes differ between --jobs 2 and --jobs 1");

    // Every shard sample was an observation of the policy, field for field.
    let out = succeed(
        Command::new(python())
            .arg(workspace_root().join("tests/python/check_policy_observations.py"))
            .args([&dump, &shards]),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["mismatch_count"], 0, "{report}");
    assert_eq!(report["missing_count"], 0, "{report}");
    // 80 m at 5 m/s: about 16 s, 2.5 s skipped and 2 s of label horizon: ~45 samples each.
    assert!(report["compared"].as_u64().unwrap() >= 40, "{report}");

    // The policy's answers are recorded on their own topic, one per step, read back with the
    // official MCAP readers; nothing else is amiss in the files.
    let report = read_episodes(&second);
    for (episode, e) in report.as_object().unwrap() {
        assert_eq!(e["problems"], serde_json::json!([]), "{episode}: {e}");
        let counts = &e["counts"];
        assert!(
            counts["/ego/state"].as_u64().unwrap() > 200,
            "{episode}: {counts}"
        );
        assert_eq!(
            counts["/policy/action"], counts["/ego/state"],
            "{episode}: {counts}"
        );
    }
    #[cfg(feature = "rerun")]
    policy_waypoints_show_in_rerun(&second, dir.path());
}

/// A policy that always answers "stand still" (every waypoint at the ego): TransFuser++'s
/// agent restarts a car that has stood for 55 s (1100 steps at 20 Hz) by creeping for 20 steps,
/// and so does the evaluation; with `--no-creep` the car stays where it is. The 80 m route's
/// time limit (69 s) leaves room for one restart.
#[test]
fn a_vehicle_that_stands_for_55_s_is_restarted_as_transfusers_agent_does() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    let stand = format!(
        "'{}' -c \"import mvdata.policy as p; p.serve(lambda obs: {{'waypoints': [[0.0, 0.0]] * 8}})\"",
        python().display()
    );
    for creeps in [true, false] {
        let record = dir.path().join(if creeps { "creep" } else { "no-creep" });
        let record_arg = record.to_string_lossy().into_owned();
        let mut extra = vec!["--policy-hz", "5", "--no-augmented-camera", "--record"];
        extra.push(&record_arg);
        if !creeps {
            extra.push("--no-creep");
        }
        let (code, _, stderr) = evaluate("ids:vehicle.lincoln.mkz_2017", &cache, &stand, &extra);
        assert_eq!(code, Some(0), "{stderr}");
        let report = read_episodes(&record);
        let (_, e) = report.as_object().unwrap().iter().next().unwrap();
        let creep = &e["creep"];
        let moved_m = e["route_s_m"][1].as_f64().unwrap() - e["route_s_m"][0].as_f64().unwrap();
        if creeps {
            assert_eq!(creep["creeping_steps"], 20, "{e}");
            assert_eq!(
                creep["held_steps"], 0,
                "nothing is ahead on this route: {e}"
            );
            let first_s = creep["first_s"].as_f64().unwrap();
            assert!(
                (54.9..55.2).contains(&first_s),
                "the first creep at {first_s} s"
            );
            assert!(moved_m > 0.3, "the creep moved the car {moved_m} m");
        } else {
            assert_eq!(creep["creeping_steps"], 0, "{e}");
            assert!(moved_m.abs() < 0.05, "standing, the car moved {moved_m} m");
        }
    }
}

/// The hand-written privileged policy (python/examples/privileged_policy.py) reads no sensor:
/// its hello names the privileged fields, and what it is sent has no camera or LiDAR. It
/// completes its routes, stands at red lights and passes none.
#[test]
fn a_privileged_policy_sees_no_sensor_and_stops_at_red_lights() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    let cache = cache.to_string_lossy().into_owned();
    let record = dir.path().join("record");
    let record = record.to_string_lossy().into_owned();
    let policy = policy_command(
        &workspace_root().join("python/examples/privileged_policy.py"),
        &[],
    );
    let vehicles = "ids:vehicle.lincoln.mkz_2017,vehicle.carlamotors.carlacola";
    let (code, json, stderr) = mvcollect(&[
        "evaluate",
        "--vehicle-set",
        vehicles,
        "--town-cache",
        &cache,
        "--policy",
        &policy,
        "--routes",
        "2",
        "--route-length-m",
        "250",
        "--traffic",
        "40",
        "--seed",
        "5",
        "--jobs",
        "2",
        "--record",
        &record,
        "--no-augmented-camera",
        "--json",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let results: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    assert_eq!(results.len(), 4);
    for r in &results {
        let s = &r["summary"];
        assert_eq!(s["end"], "completed", "{r}");
        let kinds: Vec<&str> = s["infractions"]
            .as_array()
            .unwrap()
            .iter()
            .map(|i| i["kind"].as_str().unwrap())
            .collect();
        assert!(!kinds.contains(&"red_light"), "{}: {kinds:?}", r["episode"]);
    }
    let out = succeed(
        Command::new(python())
            .arg(workspace_root().join("tests/python/red_light_stops.py"))
            .arg(&record),
    );
    let stops: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let stood: u64 = stops
        .as_object()
        .unwrap()
        .values()
        .map(|e| e["stood_at_red_steps"].as_u64().unwrap())
        .sum();
    // It met red lights and waited at them (20 Hz steps), and passed every line on green or
    // yellow.
    assert!(stood > 100, "{stops}");
    for (episode, e) in stops.as_object().unwrap() {
        for state in e["states_passed"].as_array().unwrap() {
            assert_ne!(state, 3, "{episode}: passed a stop line on red: {e}");
        }
    }

    // What a policy that names its fields is sent: no sensor field.
    let dump = dir.path().join("observations.msgpack");
    let reads = "route,speed,light_state,light_distance_m,actors,actors_mask,speed_limit_mps";
    let (code, _, stderr) = evaluate(
        "ids:vehicle.lincoln.mkz_2017",
        Path::new(&cache),
        &policy_command(
            &test_policy("dump_policy.py"),
            &[dump.to_str().unwrap(), reads],
        ),
        &[],
    );
    assert_eq!(code, Some(0), "{stderr}");
    let out = Command::new(python())
        .arg("-c")
        .arg(
            "import sys, struct, msgpack; d = open(sys.argv[1], 'rb').read(); i = 0; keys = set()\n\
             while i < len(d):\n    (n,) = struct.unpack('<I', d[i:i + 4]); keys |= set(msgpack.unpackb(d[i + 4:i + 4 + n])); i += 4 + n\n\
             print(' '.join(sorted(keys)))",
        )
        .arg(&dump)
        .output()
        .unwrap();
    let keys = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for present in [
        "actors",
        "light_state",
        "route",
        "speed_limit_mps",
        "physics",
    ] {
        assert!(
            keys.split_whitespace().any(|k| k == present),
            "{present}: {keys}"
        );
    }
    for absent in ["rgb_jpeg", "lidar_bev"] {
        assert!(
            !keys.split_whitespace().any(|k| k == absent),
            "{absent}: {keys}"
        );
    }

    // A name that is no observation field fails the policy at its hello, naming it.
    let (code, table, stderr) = evaluate(
        "ids:vehicle.lincoln.mkz_2017",
        Path::new(&cache),
        &policy_command(
            &test_policy("dump_policy.py"),
            &[dump.to_str().unwrap(), "route,lidar"],
        ),
        &[],
    );
    assert_eq!(code, Some(3), "{stderr}");
    assert!(
        format!("{table}{stderr}").contains("named `lidar` in its hello's `reads`"),
        "{table}\n{stderr}"
    );
}

#[test]
fn a_policy_that_returns_garbage_exits_or_hangs_fails_only_its_episode() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    let vehicles = vehicle_file(
        dir.path(),
        "vehicles.toml",
        &[
            "vehicle.audi.tt",
            "vehicle.mini.cooper_s",
            "vehicle.toyota.prius",
            "vehicle.lincoln.mkz_2017",
        ],
    );
    let (code, json, stderr) = evaluate(
        &vehicles,
        &cache,
        &policy_command(&test_policy("misbehaving_policy.py"), &[]),
        &["--policy-timeout-s", "2", "--json"],
    );
    assert_eq!(code, Some(3), "an episode failed: exit 3\n{stderr}");
    let results: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    let by_vehicle = |id: &str| {
        results
            .iter()
            .find(|r| r["vehicle"] == id)
            .unwrap_or_else(|| panic!("no result for {id}"))
    };
    let error = |id: &str| by_vehicle(id)["error"].as_str().unwrap_or("").to_owned();
    let nan = error("vehicle.audi.tt");
    assert!(nan.contains("returned waypoint 0 = (NaN, NaN)"), "{nan}");
    assert!(nan.contains("at 2.00 s"), "{nan}");
    let exited = error("vehicle.mini.cooper_s");
    assert!(
        exited.contains("the policy exited (exit status 7)"),
        "{exited}"
    );
    assert!(
        exited.contains("misbehaving: vehicle.mini.cooper_s exit"),
        "stderr tail: {exited}"
    );
    let hung = error("vehicle.toyota.prius");
    assert!(hung.contains("did not answer within 2 s"), "{hung}");
    // The policy was started again after each failure; the last vehicle drove its route.
    let fine = by_vehicle("vehicle.lincoln.mkz_2017");
    assert!(fine["error"].is_null(), "{fine}");
    assert_eq!(fine["summary"]["end"], "completed", "{fine}");
    assert!(
        stderr.contains("[policy w0] misbehaving: vehicle.audi.tt nan"),
        "{stderr}"
    );
    assert!(
        stderr.contains("[policy w0] a policy that prints to stdout"),
        "{stderr}"
    );
}

#[test]
fn a_policy_that_cannot_start_or_speaks_another_version_fails_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    let vehicles = vehicle_file(
        dir.path(),
        "vehicles.toml",
        &["vehicle.lincoln.mkz_2017", "vehicle.toyota.prius"],
    );
    let (code, json, stderr) = evaluate(&vehicles, &cache, "exit 5", &["--json"]);
    assert_eq!(code, Some(3), "{stderr}");
    let results: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    assert_eq!(results.len(), 2);
    for r in &results {
        let e = r["error"].as_str().unwrap();
        assert!(
            e.contains("starting the policy: the policy exited (exit status 5)"),
            "{e}"
        );
    }
    let other_version = format!(
        "{} -c \"import sys, struct, msgpack; sys.stdin.buffer.read(4); b = msgpack.packb({{'type': 'hello', 'protocol_version': 99}}); sys.stdout.buffer.write(struct.pack('<I', len(b)) + b); sys.stdout.flush(); sys.stdin.read()\"",
        python().display()
    );
    let (code, json, _) = evaluate(&vehicles, &cache, &other_version, &["--json"]);
    assert_eq!(code, Some(3));
    let results: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    let e = results[0]["error"].as_str().unwrap();
    assert!(
        e.contains("the policy speaks protocol version 99; mvdata speaks 1"),
        "{e}"
    );
}

/// Rerun shows what the policy wanted next to what the vehicle did: its waypoints on their own
/// entity, every step, equal to the recorded ones (checked with the Rerun SDK).
#[cfg(feature = "rerun")]
fn policy_waypoints_show_in_rerun(recorded: &Path, dir: &Path) {
    let entry = &mvdata_tests::manifest(recorded)[0];
    let episode = recorded.join(entry["path"].as_str().unwrap());
    let rrd = dir.join("policy.rrd");
    succeed(
        Command::new(binary("mvdata-preprocess", "mvprep"))
            .arg("rerun")
            .arg(&episode)
            .arg("-o")
            .arg(&rrd),
    );
    let out = succeed(
        Command::new(python())
            .arg(workspace_root().join("tests/python/check_rrd.py"))
            .arg("episode")
            .args([&rrd, &episode]),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["policy_answers"], report["steps"], "{report}");
}

#[test]
fn a_pytorch_model_drives_through_the_example_policy() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("model.pt");
    succeed(
        Command::new(torch_python())
            .arg(test_policy("make_torch_model.py"))
            .arg(&model),
    );
    let vehicles = vehicle_file(dir.path(), "vehicles.toml", &["vehicle.lincoln.mkz_2017"]);
    let policy = format!(
        "'{}' '{}' --model '{}'",
        torch_python().display(),
        workspace_root()
            .join("python/examples/torch_policy.py")
            .display(),
        model.display()
    );
    let (code, json, stderr) = evaluate(&vehicles, &dir.path().join("towns"), &policy, &["--json"]);
    assert_eq!(code, Some(0), "{stderr}");
    let results: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    let r = &results[0];
    assert!(r["error"].is_null(), "{r}");
    // The untrained model heads for the target points at 5 m/s: the vehicle drives on along
    // its route (steering through TransFuser++'s controller on the model's waypoints).
    let rc = r["summary"]["scores"]["route_completion"].as_f64().unwrap();
    assert!(rc > 30.0, "route completion {rc}: {r}");
}
