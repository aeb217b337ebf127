//! `scripts/baselines.sh --quick`: the baselines study's whole pipeline at toy size, from
//! collection (the wide family, unseen vehicles inside its range, the catalogue's extremes)
//! through the privileged planners and the LiDAR family (PyTorch, reading shards) to the
//! counterfactual sweeps, open- and closed-loop scores and the report.

use std::path::Path;
use std::process::Command;

use mvdata_tests::{binary, png_colour_pixels, succeed, torch_python, workspace_root};
use serde_json::Value;

const VARIANTS: [&str; 5] = ["none", "concat", "attention", "shuffled", "oracle"];
const GROUPS: [&str; 3] = ["unseen", "extremes", "train"];

fn run_quick(work: &Path) -> Value {
    let bin_dir = binary("mvdata-collector", "mvcollect")
        .parent()
        .unwrap()
        .to_path_buf();
    succeed(
        Command::new(workspace_root().join("scripts/baselines.sh"))
            .args(["--quick", "--work"])
            .arg(work)
            .env("MVDATA_BIN_DIR", &bin_dir),
    );
    serde_json::from_slice(&std::fs::read(work.join("results.json")).unwrap()).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn the_quick_baselines_study_trains_sweeps_scores_and_reports_every_model() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    let r = run_quick(&work);
    assert_eq!(r["quick"], true);

    // The data: 12 wide vehicles x 2 routes, 2 unseen ones inside their range and the two
    // extremes, every episode recorded; the samples read are those mvprep wrote.
    let c = &r["dataset"]["collections"];
    assert_eq!(c["train"]["episodes"], 24, "{c}");
    assert_eq!(c["unseen"]["episodes"], 2, "{c}");
    assert_eq!(c["extremes"]["episodes"], 2, "{c}");
    for (name, collection) in c.as_object().unwrap() {
        assert_eq!(collection["failed"], 0, "{name}: {collection}");
    }
    let index: Value =
        serde_json::from_slice(&std::fs::read(work.join("shards/index.json")).unwrap()).unwrap();
    for split in ["train", "val", "holdout"] {
        let samples = index["splits"][split]["samples"].as_u64().unwrap();
        assert!(samples > 0, "{split}");
        assert_eq!(r["dataset"]["samples"][split], samples, "{split}");
    }
    assert_eq!(index["physics"]["extended"], true);
    // The unseen vehicles were chosen inside the training set's range, and so are the extremes.
    for (vehicle, outside) in r["coverage"].as_object().unwrap() {
        assert_eq!(outside, &serde_json::json!([]), "{vehicle}");
    }
    assert_eq!(r["coverage"].as_object().unwrap().len(), 4);

    for variant in VARIANTS {
        let name = format!("planner-{variant}-s0");
        let m = &r["models"][&name];
        assert_eq!(m["variant"], variant, "{name}");
        assert_eq!(
            &m["training"]["samples"], &index["splits"]["train"]["samples"],
            "{name}"
        );
        // Training learns: the loss falls, and on val the planner beats standing still.
        let curve: Vec<f64> = m["training"]["loss_curve"]
            .as_array()
            .unwrap()
            .iter()
            .map(f)
            .collect();
        assert!(curve.len() >= 10, "{name}: {curve:?}");
        let head: f64 = curve[..3].iter().sum::<f64>() / 3.0;
        let tail: f64 = curve[curve.len() - 3..].iter().sum::<f64>() / 3.0;
        assert!(tail < 0.8 * head, "{name}: loss {head} -> {tail}");
        let val = f(&m["open_loop"]["val"]["l1_m"]);
        assert!(
            val < 0.7 * f(&r["standstill_l1_m"]["val"]),
            "{name}: val L1 {val}"
        );
        let test = &m["open_loop"]["test"];
        let groups = test["groups"].as_object().unwrap();
        assert_eq!(
            groups
                .values()
                .map(|g| g["samples"].as_u64().unwrap())
                .sum::<u64>(),
            index["splits"]["holdout"]["samples"].as_u64().unwrap()
        );
        assert!(work.join(format!("models/{name}.pt")).is_file());

        // The sweep gives every test vehicle the same observations: a physics-blind planner
        // predicts the same for all of them; a conditioned one does not.
        let sweep = &m["counterfactual"];
        assert!(
            sweep["launch_observations"].as_u64().unwrap() > 0,
            "{sweep}"
        );
        let launches: Vec<f64> = sweep["vehicles"]
            .as_object()
            .unwrap()
            .values()
            .map(|v| f(&v["launch_2s_m"]))
            .collect();
        assert_eq!(launches.len(), 4, "{sweep}");
        let spread = launches.iter().cloned().fold(f64::MIN, f64::max)
            - launches.iter().cloned().fold(f64::MAX, f64::min);
        if variant == "none" {
            assert!(spread < 1e-6, "{name}: {launches:?}");
            assert!(sweep["rho_launch"].is_null(), "{sweep}");
        } else if variant != "shuffled" {
            assert!(spread > 1e-4, "{name}: {launches:?}");
        }
    }
    let lidar = &r["models"]["lidar-none"];
    assert_eq!(lidar["family"], "lidar");
    assert!(work.join("models/lidar-none.pt").is_file());

    // Closed loop: every model (the planners read no sensor) and the expert drove each group's
    // routes to an end, none failed; each episode's DS is kept for the intervals.
    let episodes = [("unseen", 2), ("extremes", 2), ("train", 1)];
    let models: Vec<String> = VARIANTS
        .iter()
        .map(|v| format!("planner-{v}-s0"))
        .chain(["lidar-none".to_owned(), "expert".to_owned()])
        .collect();
    for name in &models {
        for (group, n) in episodes {
            let g = &r["closed_loop"][name][group];
            assert_eq!(g["episodes"], n, "{name} {group}: {g}");
            assert_eq!(g["failed"], 0, "{name} {group}: {g}");
            assert_eq!(g["ds_episodes"].as_array().unwrap().len(), n, "{g}");
            let ds = f(&g["ds"]);
            assert!((0.0..=100.0).contains(&ds), "{name} {group}: {g}");
            let ci = g["ds_ci95"].as_array().unwrap();
            assert!(f(&ci[0]) <= ds && ds <= f(&ci[1]), "{g}");
            assert!(f(&g["rc"]) > 0.0, "{name} {group}: {g}");
        }
    }
    assert_eq!(GROUPS.len(), episodes.len());
    let expert = &r["closed_loop"]["expert"]["train"];
    assert!(f(&expert["rc"]) > 90.0, "{expert}");

    // The answer and the report: the numbers of results.json, in tables, and the plots.
    let answer = &r["answer"];
    for variant in VARIANTS {
        assert_eq!(answer[variant]["seeds"], 1, "{answer}");
    }
    let report = std::fs::read_to_string(work.join("baselines.md")).unwrap();
    assert!(report.contains("## The answer"), "{report}");
    let val = format!(
        "{:.3}",
        f(&r["models"]["planner-concat-s0"]["open_loop"]["val"]["l1_m"])
    );
    assert!(report.contains(&val), "{val} not in the report");
    for plot in [
        "baselines-closed-loop.png",
        "baselines-counterfactual.png",
        "baselines-closed-loop-per-vehicle.png",
        "baselines-open-loop-per-vehicle.png",
    ] {
        assert!(
            report.contains(&format!("(img/baselines/{plot})")),
            "{plot} not linked"
        );
        let ((width, height), coloured) = png_colour_pixels(&work.join("img/baselines").join(plot));
        assert!(width >= 800 && height >= 400, "{plot}: {width} x {height}");
        // Bars in the models' colours, not an empty frame.
        assert!(coloured > 2000, "{plot}: {coloured} coloured pixels");
    }

    // A second run finds every stage done and writes the same results.
    let again = run_quick(&work);
    assert_eq!(again, r);

    // Training is reproducible from its seed in a new process, the initial weights included
    // (this torch seeds its generator at random when it starts).
    let open_loop_of_a_training = |out: &str| -> Value {
        let done = Command::new(torch_python())
            .arg(workspace_root().join("baselines/train.py"))
            .arg("--shards")
            .arg(work.join("shards"))
            .args([
                "--physics",
                "none",
                "--steps",
                "3",
                "--batch-size",
                "8",
                "--threads",
                "1",
            ])
            .arg("--out")
            .arg(dir.path().join(out))
            .output()
            .unwrap();
        assert!(
            done.status.success(),
            "{}",
            String::from_utf8_lossy(&done.stderr)
        );
        let printed: Value = serde_json::from_slice(&done.stdout).unwrap();
        printed["open_loop"].clone()
    };
    let first = open_loop_of_a_training("first.pt");
    assert!(f(&first["val"]["l1_m"]) > 0.0, "{first}");
    assert_eq!(open_loop_of_a_training("second.pt"), first);
}
