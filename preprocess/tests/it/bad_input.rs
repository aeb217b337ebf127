//! Corrupt, truncated and foreign episode files: each is skipped with an error naming the file
//! and what is wrong (exit code 3), or is fatal with --strict; nothing panics.

use std::process::Command;

use mvdata_preprocess::fixture::{Options, output_dir, write_episode};

fn mvprep(args: &[&str]) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_mvprep"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_good_fixture_makes_samples_with_exact_labels() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("in");
    output_dir(&root, &[("good", "vehicle.lincoln.mkz_2017")]);
    write_episode(
        &root.join("episodes/good.mcap"),
        "vehicle.lincoln.mkz_2017",
        &Options::default(),
    );
    let out = dir.path().join("ds");
    let (code, stderr) = mvprep(&[
        "shards",
        root.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--val-fraction",
        "0",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap()).unwrap();
    // 200 steps = 10 s; frames every 0.25 s from 2.5 s while 2 s of horizon remain: 2.5 .. 7.95.
    let shard = &index["splits"]["train"]["shards"][0];
    let samples =
        mvdata_preprocess::shard::read_all(&out.join(shard["path"].as_str().unwrap())).unwrap();
    assert_eq!(samples.len(), 22);
    assert_eq!(samples[0].time_s, 2.5);
    let wps = samples[0].waypoints.as_f32();
    for k in 0..8 {
        assert!((wps[2 * k] - 1.25 * (k + 1) as f32).abs() < 1e-4, "{wps:?}");
        assert!(wps[2 * k + 1].abs() < 1e-6);
    }
    assert_eq!(samples[0].speed, 5.0);
    assert_eq!(samples[0].command, 4);
    assert_eq!(samples[0].control.as_f32(), [0.3, 0.0, 0.0]);
    assert_eq!(samples[0].target_point.as_f32(), [20.0, 0.0]);
    // BEV converted from the grid's interleaved cells to [2][256][256]: sample k is step
    // 50 + 5k, whose 'above' count at the centre cell the fixture set to step % 6.
    for (k, s) in samples.iter().enumerate() {
        assert_eq!(
            s.lidar_bev.data[256 * 256 + 128 * 256 + 128] as usize,
            (50 + 5 * k) % 6
        );
        assert_eq!(s.lidar_bev.data[128 * 256 + 128], 0);
    }
    // Random access agrees with the stream.
    let k = 7;
    let one = mvdata_preprocess::shard::read_sample(
        &out.join(shard["path"].as_str().unwrap()),
        &out.join(shard["index_path"].as_str().unwrap()),
        k,
    )
    .unwrap();
    assert_eq!(one, samples[k]);
}

#[test]
fn standing_samples_are_counted_and_thinned_to_a_share() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("in");
    output_dir(&root, &[("waits", "vehicle.lincoln.mkz_2017")]);
    // 20 s: driving until 5 s, then standing (a long red light).
    let options = Options {
        steps: 400,
        stand_from_s: Some(5.0),
        ..Options::default()
    };
    write_episode(
        &root.join("episodes/waits.mcap"),
        "vehicle.lincoln.mkz_2017",
        &options,
    );
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec![
            "shards",
            root.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ];
        args.extend(["--val-fraction", "0"]);
        args.extend(extra);
        let (code, stderr) = mvprep(&args);
        assert_eq!(code, Some(0), "{stderr}");
        let read = |f: &str| -> serde_json::Value {
            serde_json::from_str(&std::fs::read_to_string(out.join(f)).unwrap()).unwrap()
        };
        let stats = read("stats.json");
        let all = stats["splits"]["train"]["all"].clone();
        let shard = read("index.json")["splits"]["train"]["shards"][0]["path"]
            .as_str()
            .unwrap()
            .to_owned();
        let samples = mvdata_preprocess::shard::read_all(&out.join(shard)).unwrap();
        (all, samples)
    };
    // Samples 2.5 .. 17.75 s (62): those from 5 s on stand once their 0.1 m/s is reached;
    // the speed is exactly 0 from 5 s, so 10 move (2.5 .. 4.75) and 52 stand.
    let (all, samples) = run("all", &[]);
    assert_eq!(all["samples"], 62);
    assert!(
        (all["standing_share"].as_f64().unwrap() - 52.0 / 62.0).abs() < 1e-9,
        "{all}"
    );
    assert_eq!(samples.iter().filter(|s| s.speed < 0.1).count(), 52);
    // At most a third standing: all 10 moving samples and 5 standing ones, spread over the wait.
    let (all, samples) = run("third", &["--max-standing-share", "0.3333334"]);
    assert_eq!(all["samples"], 15, "{all}");
    assert!((all["standing_share"].as_f64().unwrap() - 5.0 / 15.0).abs() < 1e-9);
    let standing: Vec<f64> = samples
        .iter()
        .filter(|s| s.speed < 0.1)
        .map(|s| s.time_s)
        .collect();
    assert_eq!(standing.len(), 5);
    assert!(standing[0] < 8.0 && standing[4] > 15.0, "{standing:?}");
    assert_eq!(samples.iter().filter(|s| s.speed >= 0.1).count(), 10);
}

/// Builds an input with one good and one broken episode; returns the broken file's path.
fn with_broken(
    dir: &std::path::Path,
    name: &str,
    make: impl FnOnce(&std::path::Path),
) -> std::path::PathBuf {
    let root = dir.join("in");
    output_dir(
        &root,
        &[
            ("good", "vehicle.lincoln.mkz_2017"),
            (name, "vehicle.audi.tt"),
        ],
    );
    write_episode(
        &root.join("episodes/good.mcap"),
        "vehicle.lincoln.mkz_2017",
        &Options::default(),
    );
    let bad = root.join(format!("episodes/{name}.mcap"));
    make(&bad);
    bad
}

#[test]
fn every_broken_episode_is_named_skipped_or_fatal_with_strict() {
    type Breaker = Box<dyn Fn(&std::path::Path)>;
    let cases: Vec<(&str, Breaker, &str)> = vec![
        (
            "truncated",
            Box::new(|p| {
                write_episode(p, "vehicle.audi.tt", &Options::default());
                let bytes = std::fs::read(p).unwrap();
                std::fs::write(p, &bytes[..bytes.len() * 6 / 10]).unwrap();
            }),
            "truncated",
        ),
        (
            "flipped",
            Box::new(|p| {
                write_episode(p, "vehicle.audi.tt", &Options::default());
                let mut bytes = std::fs::read(p).unwrap();
                // A byte in the middle of the first chunk's compressed records.
                let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
                let chunk = &summary.chunk_indexes[0];
                let i = (chunk.chunk_start_offset + chunk.chunk_length - chunk.compressed_size / 2)
                    as usize;
                bytes[i] ^= 0x40;
                std::fs::write(p, bytes).unwrap();
            }),
            "MCAP",
        ),
        (
            "not_mcap",
            Box::new(|p| std::fs::write(p, b"PK\x03\x04 this is a zip, not an episode").unwrap()),
            "not an MCAP file",
        ),
        (
            "foreign",
            Box::new(|p| {
                write_episode(
                    p,
                    "vehicle.audi.tt",
                    &Options {
                        topics_prefix: "/other",
                        ..Options::default()
                    },
                )
            }),
            "no /vehicle/physics",
        ),
        (
            "no_physics",
            Box::new(|p| {
                write_episode(
                    p,
                    "vehicle.audi.tt",
                    &Options {
                        physics: false,
                        ..Options::default()
                    },
                )
            }),
            "no /vehicle/physics",
        ),
        (
            "no_frames",
            Box::new(|p| {
                write_episode(
                    p,
                    "vehicle.audi.tt",
                    &Options {
                        sensors: false,
                        ..Options::default()
                    },
                )
            }),
            "no sensor frames",
        ),
        (
            "rewound",
            Box::new(|p| {
                write_episode(
                    p,
                    "vehicle.audi.tt",
                    &Options {
                        rewound_step: Some(120),
                        ..Options::default()
                    },
                )
            }),
            "/ego/state at 6000000000 ns goes back in time (5 s after 5.95 s)",
        ),
        ("missing", Box::new(|_| {}), "cannot read"),
    ];
    for (name, make, reason) in cases {
        let dir = tempfile::tempdir().unwrap();
        let bad = with_broken(dir.path(), name, make);
        let input = dir.path().join("in");
        let out = dir.path().join("ds");
        let (code, stderr) = mvprep(&[
            "shards",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--val-fraction",
            "0",
        ]);
        assert_eq!(code, Some(3), "{name}: {stderr}");
        assert!(
            stderr.contains(bad.to_str().unwrap()),
            "{name}: the file is not named: {stderr}"
        );
        assert!(
            stderr.contains(reason),
            "{name}: `{reason}` not in {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        // The good episode still made its samples; the skip is in stats.json.
        let index: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("index.json")).unwrap())
                .unwrap();
        assert_eq!(index["splits"]["train"]["samples"], 22, "{name}");
        let stats = std::fs::read_to_string(out.join("stats.json")).unwrap();
        assert!(
            stats.contains(name),
            "{name}: skip not reported in stats.json"
        );

        let strict_out = dir.path().join("strict");
        let (code, stderr) = mvprep(&[
            "shards",
            input.to_str().unwrap(),
            "-o",
            strict_out.to_str().unwrap(),
            "--strict",
        ]);
        assert_eq!(code, Some(1), "{name}: {stderr}");
        assert!(stderr.contains(reason), "{name}: {stderr}");
        assert!(!strict_out.exists(), "{name}: a failed run left a dataset");
        let leftovers: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains("partial"))
            .collect();
        assert!(
            leftovers.is_empty(),
            "{name}: temporary directory left behind"
        );
    }
}

#[test]
fn an_existing_output_and_a_missing_manifest_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr) = mvprep(&[
        "shards",
        dir.path().join("nothing").to_str().unwrap(),
        "-o",
        dir.path().join("ds").to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1));
    assert!(
        stderr.contains("is not an mvcollect output") && stderr.contains("nothing"),
        "{stderr}"
    );
    let (code, stderr) = mvprep(&[
        "shards",
        dir.path().to_str().unwrap(),
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    assert_eq!(code, Some(1));
    assert!(stderr.contains("already exists"), "{stderr}");
}

/// Inputs the `episode` fuzz target found (fuzz/): each must give an error, never abort.
#[test]
fn fuzz_regressions_are_errors_not_crashes() {
    use mvdata_preprocess::episode::{Wanted, read_episode_bytes};
    use mvdata_preprocess::fixture::{apply_edits, episode_bytes};
    let valid = episode_bytes(
        "vehicle.lincoln.mkz_2017",
        &Options {
            steps: 80,
            ..Options::default()
        },
    );
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let edits = std::fs::read(entry.unwrap().path()).unwrap();
        let mut bytes = valid.clone();
        apply_edits(&mut bytes, &edits);
        let result = read_episode_bytes(
            &bytes,
            std::path::Path::new("edited.mcap"),
            Wanted {
                depth: true,
                semantic: true,
            },
        );
        assert!(result.is_err(), "an edited episode decoded");
        seen += 1;
    }
    assert!(seen >= 1);
}
