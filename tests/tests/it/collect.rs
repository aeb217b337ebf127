//! The main job end to end: a short collection of a few vehicles, read back by the official
//! Python MCAP readers; determinism across --jobs and shards; resume after a killed run; a
//! failing episode recorded as failed while the others finish.

use std::path::Path;
use std::process::Command;

use mvdata_schemas::catalogue;
use mvdata_tests::{
    binary, episode_hashes, manifest, mvcollect, mvcollect_with_env, partial_files, python,
    sha256_file, short_world, succeed, vehicle_file, workspace_root,
};
use serde_json::Value;

const VEHICLES: [&str; 3] = [
    "vehicle.lincoln.mkz_2017",
    "vehicle.carlamotors.firetruck",
    "vehicle.micro.microlino",
];

/// A vehicle file with a few catalogue cars.
fn vehicles_file(dir: &Path) -> String {
    vehicle_file(dir, "vehicles.toml", &VEHICLES)
}

fn collect(vehicles: &str, out: &Path, extra: &[&str]) -> (Option<i32>, String, String) {
    let out = out.to_string_lossy().into_owned();
    let mut args = vec!["--vehicle-set", vehicles, "--out", &out];
    args.extend(short_world("4"));
    args.extend_from_slice(extra);
    mvcollect(&args)
}

#[test]
fn a_short_catalogue_run_reads_back_with_the_python_mcap_readers() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = vehicles_file(dir.path());
    let out = dir.path().join("data");
    let report_path = dir.path().join("report.json");
    let (code, stdout, stderr) = collect(
        &vehicles,
        &out,
        &["--jobs", "2", "--report", report_path.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stdout.contains("| vehicle.carlamotors.firetruck | 1 |"),
        "{stdout}"
    );

    let manifest: Vec<Value> = manifest(&out);
    assert_eq!(manifest.len(), 3);
    // The run's report: its frames are the manifest's, a frame every 5th step of each episode
    // (the first at step 0), and SUMO's own step is part of the SUMO stage.
    let report: Value = serde_json::from_slice(&std::fs::read(&report_path).unwrap()).unwrap();
    let frames: u64 = manifest.iter().map(|e| e["frames"].as_u64().unwrap()).sum();
    assert_eq!(report["frames"], frames);
    let (steps, episodes) = (report["steps"].as_u64().unwrap(), manifest.len() as u64);
    assert!(
        (5 * frames - 4 * episodes..=5 * frames).contains(&steps),
        "{steps} steps for {frames} frames"
    );
    let t = &report["timings"];
    let (sumo_s, in_step_s) = (
        t["sumo_s"].as_f64().unwrap(),
        t["sumo_step_s"].as_f64().unwrap(),
    );
    assert!(in_step_s > 0.0 && in_step_s < sumo_s, "{t}");
    for (entry, id) in manifest.iter().zip(VEHICLES) {
        assert_eq!(entry["vehicle"], id);
        for key in [
            "episode",
            "path",
            "town",
            "seed",
            "status",
            "frames",
            "route_completion",
            "infraction_penalty",
            "driving_score",
            "sha256",
        ] {
            assert!(!entry[key].is_null(), "manifest lacks {key}");
        }
        assert!(matches!(
            entry["status"].as_str(),
            Some("clean" | "infraction")
        ));
        let file = out.join(entry["path"].as_str().unwrap());
        let (bytes, sha) = sha256_file(&file);
        assert_eq!(entry["sha256"], sha.as_str());
        assert_eq!(entry["bytes"], bytes);
    }
    assert!(partial_files(&out).is_empty());

    let reader = workspace_root().join("tests/python/read_episodes.py");
    let report = Command::new(python())
        .arg(reader)
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        report.status.success(),
        "{}",
        String::from_utf8_lossy(&report.stderr)
    );
    let report: Value = serde_json::from_slice(&report.stdout).unwrap();
    // Street furniture: trees (vegetation 9), street-light poles (5) and bins or bus stops
    // (static 19) are in the camera's view over the three routes.
    let seen: std::collections::BTreeSet<u64> = manifest
        .iter()
        .flat_map(|e| {
            report[e["episode"].as_str().unwrap()]["semantic_classes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_u64().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    for class in [5, 9, 19] {
        assert!(seen.contains(&class), "class {class} never seen: {seen:?}");
    }
    for entry in &manifest {
        let episode = &report[entry["episode"].as_str().unwrap()];
        assert_eq!(
            episode["problems"],
            serde_json::json!([]),
            "{}",
            entry["episode"]
        );
        let counts = &episode["counts"];
        let steps = counts["/ego/state"].as_u64().unwrap();
        let frames = entry["frames"].as_u64().unwrap();
        // State every 0.05 s step, sensors every 5th step (4 Hz), physics once, summary once.
        for topic in [
            "/ego/state",
            "/ego/control",
            "/expert/plan",
            "/route/target",
            "/traffic_lights",
            "/tf",
        ] {
            assert_eq!(counts[topic], steps, "{topic}");
        }
        assert_eq!(frames, steps.div_ceil(5));
        for topic in [
            "/camera/front/rgb",
            "/camera/front/depth",
            "/camera/front/semantic",
            "/lidar/points",
            "/lidar/bev",
            "/scene/actors",
            "/camera/front/calibration",
        ] {
            assert_eq!(counts[topic], frames, "{topic}");
        }
        assert_eq!(counts["/vehicle/physics"], 1);
        assert_eq!(counts["/episode/summary"], 1);
        // The large payloads are in chunks of their own: each frame's depth and semantics, and
        // the point clouds of 8 frames at a time (the last chunk has the rest).
        let mut sweeps_per_chunk = Vec::new();
        for chunk in episode["chunks"].as_array().unwrap() {
            let chunk = chunk.as_object().unwrap();
            let heavy = |topic: &str| {
                topic.starts_with("/camera/")
                    && (topic.ends_with("/depth") || topic.ends_with("/semantic"))
            };
            if let Some(sweeps) = chunk.get("/lidar/points") {
                assert_eq!(chunk.len(), 1, "{chunk:?}");
                sweeps_per_chunk.push(sweeps.as_u64().unwrap());
            } else if chunk.keys().any(|topic| heavy(topic)) {
                assert!(chunk.keys().all(|topic| heavy(topic)), "{chunk:?}");
            }
        }
        let full = (frames / 8) as usize;
        let mut expected = vec![8; full];
        expected.extend((frames % 8 > 0).then_some(frames % 8));
        assert_eq!(sweeps_per_chunk, expected);
        let schemas = &episode["schemas"];
        assert_eq!(schemas["/camera/front/rgb"], "foxglove.CompressedImage");
        assert_eq!(schemas["/lidar/points"], "foxglove.PointCloud");
        assert_eq!(schemas["/lidar/bev"], "foxglove.Grid");
        assert_eq!(schemas["/tf"], "foxglove.FrameTransforms");
        assert_eq!(schemas["/scene/actors"], "foxglove.SceneUpdate");
        assert_eq!(schemas["/ego/state"], "mv.EgoState");
        assert_eq!(schemas["/bev/semantic"], "foxglove.Grid");
        assert_eq!(schemas["/bev/semantic_augmented"], "foxglove.Grid");
        assert_eq!(schemas["/camera/augmented/rgb"], "foxglove.CompressedImage");
        assert_eq!(schemas["/camera/augmented/shift"], "mv.CameraShift");
        assert_eq!(episode["image_size"], serde_json::json!([1024, 256]));
        assert!(episode["points_first_frame"].as_u64().unwrap() > 20_000);
        // Road, sky and ground are in every view.
        for class in [7, 13, 14] {
            assert!(
                episode["semantic_classes"]
                    .as_array()
                    .unwrap()
                    .contains(&Value::from(class)),
                "class {class}"
            );
        }
        assert_eq!(
            episode["tf_frames"],
            serde_json::json!([
                ["world", "ego"],
                ["ego", "lidar"],
                ["ego", "camera_front"],
                ["ego", "camera_augmented"]
            ])
        );
        assert_eq!(
            episode["attachments"],
            serde_json::json!(["grid4x4-b100-l2-w3.5-limits30-80-tls40-walk-kerb.net.xml"])
        );
        let meta = &episode["metadata"]["mvdata.episode"];
        assert_eq!(meta["vehicle"], entry["vehicle"]);
        assert_eq!(meta["seed"], "4");

        // The physics message is the profile.
        let profile = catalogue()
            .iter()
            .find(|p| p.id == entry["vehicle"])
            .unwrap();
        let physics = &episode["physics"];
        assert_eq!(physics["id"], profile.id.as_str());
        assert_eq!(physics["mass_kg"].as_f64().unwrap(), profile.mass_kg);
        assert_eq!(
            physics["wheelbase_m"].as_f64().unwrap(),
            profile.wheelbase_m
        );
        assert_eq!(
            physics["gears"].as_array().unwrap().len(),
            profile.gears.len()
        );
        let layout = mvdata_schemas::PhysicsLayout::default();
        let vector: Vec<f64> = physics["physics_vector"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(vector, layout.vector(profile).unwrap().values);
        assert_eq!(
            physics["dimension_names"].as_array().unwrap().len(),
            layout.len()
        );
        let summary = &episode["summary"];
        assert_eq!(summary["vehicle"], entry["vehicle"]);
        assert_eq!(summary["status"], entry["status"]);
        assert_eq!(
            summary["frames"].as_str().unwrap().parse::<u64>().unwrap(),
            frames
        );
        // The town's pedestrians (60 by default) walk past every route: the scene has them,
        // tagged, the LiDAR hits them, and the camera labels them CARLA's class 4.
        let kinds = &episode["actor_kinds"];
        assert!(kinds["vehicle"].as_u64().unwrap() > 0, "{kinds}");
        assert!(episode["pedestrians"].as_u64().unwrap() > 0, "{kinds}");
        assert!(
            episode["lidar_points_on_pedestrians"].as_u64().unwrap() > 0,
            "{}",
            entry["episode"]
        );
        assert!(
            episode["semantic_classes"]
                .as_array()
                .unwrap()
                .contains(&Value::from(4)),
            "{}",
            entry["episode"]
        );
    }
}

#[test]
fn files_are_identical_for_any_jobs_threads_and_shard_split_and_seeds_matter() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = vehicles_file(dir.path());
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let threads = dir.path().join("threads");
    assert_eq!(
        collect(
            &vehicles,
            &one,
            &["--jobs", "1", "--threads-per-worker", "1"]
        )
        .0,
        Some(0)
    );
    assert_eq!(collect(&vehicles, &two, &["--jobs", "2"]).0, Some(0));
    // The camera and the LiDAR spread over several threads.
    assert_eq!(
        collect(
            &vehicles,
            &threads,
            &["--jobs", "1", "--threads-per-worker", "3"]
        )
        .0,
        Some(0)
    );
    let reference = episode_hashes(&one);
    assert_eq!(reference.len(), 3);
    assert_eq!(episode_hashes(&two), reference);
    assert_eq!(episode_hashes(&threads), reference);

    // The same plan split into two shards on two "machines", one without SIMD and one with
    // SSE2 only: libjpeg-turbo gives the same JPEG bytes on any x86 CPU.
    let mut args = vec!["plan", "--vehicle-set", &vehicles];
    args.extend(short_world("4").into_iter().filter(|a| *a != "--quiet"));
    let (code, plan, stderr) = mvcollect(&args);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(plan.lines().count(), 3);
    let plan_file = dir.path().join("jobs.jsonl");
    std::fs::write(&plan_file, plan).unwrap();
    let mut merged = std::collections::BTreeMap::new();
    let mut parts = Vec::new();
    for (shard, simd) in [("0/2", "JSIMD_FORCENONE"), ("1/2", "JSIMD_FORCESSE2")] {
        let out = dir.path().join(format!("shard{}", &shard[..1]));
        let (code, _, stderr) = mvcollect_with_env(
            &[
                "run",
                "--plan",
                plan_file.to_str().unwrap(),
                "--shard",
                shard,
                "--out",
                out.to_str().unwrap(),
                "--quiet",
            ],
            &[(simd, "1")],
        );
        assert_eq!(code, Some(0), "{stderr}");
        merged.extend(episode_hashes(&out));
        parts.push(out.to_string_lossy().into_owned());
    }
    assert_eq!(merged, reference);

    // Another seed gives other data.
    let other = dir.path().join("other");
    let out = other.to_string_lossy().into_owned();
    let mut args = vec!["--vehicle-set", vehicles.as_str(), "--out", &out];
    args.extend(short_world("5"));
    let (code, _, _) = mvcollect(&args);
    assert_eq!(code, Some(0));
    let other_hashes: Vec<String> = episode_hashes(&other).into_values().collect();
    assert!(reference.values().all(|h| !other_hashes.contains(h)));

    merging_parts(dir.path(), &parts, &one, &other, &plan_file);
}

/// `mvcollect merge` on the two parts of `files_are_identical_...`: what does not make one
/// plan is refused by name; merged, the parts are the one-machine run `one` byte for byte.
fn merging_parts(dir: &Path, parts: &[String], one: &Path, other: &Path, plan_file: &Path) {
    let merge = |args: &[&str], out: &Path| {
        let mut all = vec!["merge"];
        all.extend(args);
        all.extend(["-o", out.to_str().unwrap()]);
        mvcollect(&all)
    };
    let (p0, p1) = (parts[0].as_str(), parts[1].as_str());
    let refused = |args: &[&str], expected: &[&str]| {
        let out = dir.join("refused");
        let (code, _, stderr) = merge(args, &out);
        assert_eq!(code, Some(1), "{args:?}: {stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{args:?}: `{e}` not in: {stderr}");
        }
        assert!(!out.join("manifest.jsonl").exists());
    };
    refused(&[p0], &["shard(s) [1] of 2 missing"]);
    refused(&[p0, p0, p1], &[p0, "both hold shard 0/2"]);
    let other = other.to_str().unwrap();
    refused(
        &[p0, other],
        &[other, "parts of different plans", "shard 0/1"],
    );
    // A corrupt copy of part 1: one byte of one episode flipped.
    let bad = dir.join("shard1-bad");
    let copied = Command::new("cp")
        .args(["-r", p1])
        .arg(&bad)
        .status()
        .unwrap();
    assert!(copied.success());
    let episode = std::fs::read_dir(bad.join("episodes"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let mut bytes = std::fs::read(&episode).unwrap();
    bytes[1000] ^= 0xff;
    std::fs::write(&episode, bytes).unwrap();
    let name = episode.file_stem().unwrap().to_str().unwrap();
    refused(
        &[p0, bad.to_str().unwrap()],
        &["shard1-bad", name, "SHA-256"],
    );
    // A part resumed as another shard of the plan is refused too.
    let (code, _, stderr) = mvcollect(&[
        "run",
        "--plan",
        plan_file.to_str().unwrap(),
        "--shard",
        "1/2",
        "--out",
        p0,
        "--resume",
        "--quiet",
    ]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("holds shard 0/2 of plan") && stderr.contains("this run is shard 1/2"),
        "{stderr}"
    );

    // In place: the manifest points into the parts, and mvprep reads it as one dataset.
    let pointing = dir.join("pointing");
    let (code, table, stderr) = merge(&[p1, p0], &pointing);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        table.contains("| vehicle.carlamotors.firetruck | 1 |"),
        "{table}"
    );
    let lines = std::fs::read_to_string(pointing.join("manifest.jsonl")).unwrap();
    assert!(lines.contains("\"path\":\"../shard0/episodes/"), "{lines}");
    let shards = dir.join("shards");
    succeed(
        Command::new(binary("mvdata-preprocess", "mvprep"))
            .arg("shards")
            .arg(&pointing)
            .arg("-o")
            .arg(&shards),
    );
    let index: Value =
        serde_json::from_slice(&std::fs::read(shards.join("index.json")).unwrap()).unwrap();
    let episodes: u64 = index["splits"]
        .as_object()
        .unwrap()
        .values()
        .map(|s| s["episodes"].as_u64().unwrap())
        .sum();
    let clean = manifest(&pointing)
        .iter()
        .filter(|e| e["status"] == "clean")
        .count();
    assert!(clean > 0);
    assert_eq!(episodes, clean as u64, "{index}");

    // Moved: the same manifest, run record and episode files as the one-machine run.
    let moved = dir.join("moved");
    let (code, _, stderr) = merge(&[p0, p1, "--move"], &moved);
    assert_eq!(code, Some(0), "{stderr}");
    for file in ["manifest.jsonl", "run.json"] {
        assert_eq!(
            std::fs::read(moved.join(file)).unwrap(),
            std::fs::read(one.join(file)).unwrap(),
            "{file}"
        );
    }
    assert_eq!(episode_hashes(&moved), episode_hashes(one));
    assert_eq!(
        std::fs::read_dir(Path::new(p0).join("episodes"))
            .unwrap()
            .count(),
        0
    );
}

#[test]
fn a_killed_run_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = vehicles_file(dir.path());
    let reference_dir = dir.path().join("reference");
    assert_eq!(
        collect(&vehicles, &reference_dir, &["--jobs", "1"]).0,
        Some(0)
    );
    let reference = episode_hashes(&reference_dir);

    // Start a run and kill it (and its workers) with SIGKILL once the first episode is done.
    let out = dir.path().join("killed");
    let out_s = out.to_string_lossy().into_owned();
    let mut args = vec![
        "--vehicle-set",
        vehicles.as_str(),
        "--out",
        &out_s,
        "--jobs",
        "1",
    ];
    args.extend(short_world("4"));
    use std::os::unix::process::CommandExt;
    let mut child = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(&args)
        .process_group(0)
        .spawn()
        .unwrap();
    let manifest = out.join("manifest.jsonl");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while std::fs::read_to_string(&manifest).map_or(0, |t| t.lines().count()) < 1 {
        assert!(
            std::time::Instant::now() < deadline,
            "the first episode never finished"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let group = format!("-{}", child.id());
    Command::new("kill")
        .args(["-KILL", "--", &group])
        .status()
        .unwrap();
    child.wait().unwrap();
    let finished = std::fs::read_to_string(&manifest).unwrap().lines().count();
    assert!(finished < 3, "the run finished before it was killed");

    // Without --resume the output directory is refused; with it, the rest is recorded.
    let (code, _, stderr) = collect(&vehicles, &out, &["--jobs", "1"]);
    assert_eq!(code, Some(1));
    assert!(stderr.contains("--resume"), "{stderr}");
    let (code, _, stderr) = collect(&vehicles, &out, &["--jobs", "2", "--resume"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stderr.contains(&format!("({finished} kept from a previous run)")),
        "{stderr}"
    );
    assert_eq!(episode_hashes(&out), reference);
    assert!(partial_files(&out).is_empty());
}

#[test]
fn a_failing_episode_is_recorded_as_failed_and_the_others_finish() {
    let dir = tempfile::tempdir().unwrap();
    let vehicles = vehicles_file(dir.path());
    let mut args = vec!["plan", "--vehicle-set", &vehicles];
    args.extend(short_world("4").into_iter().filter(|a| *a != "--quiet"));
    let (_, plan, _) = mvcollect(&args);
    // The second job drives in a network that crashes SUMO.
    let broken = dir.path().join("broken.net.xml");
    std::fs::write(
        &broken,
        "<net><edge id=\"e\" from=\"nowhere\" to=\"x\"><lane id=\"e_0\"/></edge></net>",
    )
    .unwrap();
    let jobs: Vec<String> = plan
        .lines()
        .enumerate()
        .map(|(i, line)| {
            let mut job: Value = serde_json::from_str(line).unwrap();
            if i == 1 {
                job["town"] = serde_json::json!({ "file": broken });
            }
            job.to_string()
        })
        .collect();
    let plan_file = dir.path().join("jobs.jsonl");
    std::fs::write(&plan_file, jobs.join("\n")).unwrap();
    let out = dir.path().join("out");
    let (code, _, stderr) = mvcollect(&[
        "run",
        "--plan",
        plan_file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--retries",
        "1",
        "--quiet",
        "--json",
    ]);
    assert_eq!(
        code,
        Some(3),
        "exit code 3: finished with data loss; {stderr}"
    );
    let manifest: Vec<Value> = manifest(&out);
    assert_eq!(manifest.len(), 3);
    assert_eq!(manifest[1]["status"], "failed");
    assert_eq!(manifest[1]["attempts"], 2);
    let error = manifest[1]["error"].as_str().unwrap();
    assert!(
        error.contains("SUMO crashed loading it") && error.contains("broken.net.xml"),
        "{error}"
    );
    for i in [0, 2] {
        assert!(
            matches!(manifest[i]["status"].as_str(), Some("clean" | "infraction")),
            "{}",
            manifest[i]
        );
        assert!(out.join(manifest[i]["path"].as_str().unwrap()).is_file());
    }
    assert!(!out.join(manifest[1]["path"].as_str().unwrap()).exists());
}

/// Plans are checked against their town before anything runs: every job's route is planned
/// when the plan is made. An OpenStreetMap file plans for every train vehicle (and nothing but
/// the plan is on stdout); a single road of 360 m, where every walk ends at a dead end, is
/// refused by `mvcollect plan` and by the main job, naming the town and why, and nothing is
/// recorded.
#[test]
fn a_town_that_cannot_host_the_routes_is_refused_at_plan_time() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("towns");
    let cache = cache.to_str().unwrap();
    let osm = workspace_root().join("traffic/tests/data/grid-town.osm");
    let (code, plan, stderr) = mvcollect(&[
        "plan",
        "--vehicle-set",
        "train",
        "--net",
        osm.to_str().unwrap(),
        "--routes",
        "1",
        "--route-length-m",
        "300",
        "--town-cache",
        cache,
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let jobs: Vec<Value> = plan
        .lines()
        .map(|l| serde_json::from_str(l).expect("only JSON jobs on stdout"))
        .collect();
    let train = catalogue()
        .iter()
        .filter(|p| p.role == mvdata_schemas::Role::Train)
        .count();
    assert_eq!(jobs.len(), train);
    assert!(
        jobs[0]["episode"]
            .as_str()
            .unwrap()
            .contains("__grid-town__")
    );

    let road = dir.path().join("lane.osm");
    std::fs::write(
        &road,
        r#"<?xml version="1.0" encoding="UTF-8"?>
<osm version="0.6" generator="mvdata-tests">
  <node id="1" version="1" lat="52.5200" lon="13.4000"/>
  <node id="2" version="1" lat="52.5200" lon="13.4027"/>
  <node id="3" version="1" lat="52.5200" lon="13.4054"/>
  <way id="10" version="1">
    <nd ref="1"/><nd ref="2"/><nd ref="3"/>
    <tag k="highway" v="residential"/>
  </way>
</osm>
"#,
    )
    .unwrap();
    let world = [
        "--net",
        road.to_str().unwrap(),
        "--routes",
        "1",
        "--route-length-m",
        "1000",
        "--town-cache",
        cache,
    ];
    let (code, plan, stderr) = mvcollect(&[&["plan"], &world[..]].concat());
    assert_eq!(code, Some(1), "{stderr}");
    assert_eq!(plan, "");
    assert!(stderr.contains("town lane ("), "{stderr}");
    assert!(
        stderr.contains("cannot host the route of episode"),
        "{stderr}"
    );
    assert!(
        stderr.contains("1000 m, vehicle class passenger"),
        "{stderr}"
    );
    assert!(
        stderr.contains("no through-edges that vehicle class passenger may drive"),
        "{stderr}"
    );

    let out = dir.path().join("data");
    let (code, _, stderr) =
        mvcollect(&[&world[..], &["--out", out.to_str().unwrap(), "--quiet"]].concat());
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("cannot host the route"), "{stderr}");
    assert!(!out.join("episodes").exists());
}
