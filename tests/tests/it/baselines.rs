//! `scripts/baselines.sh --quick`: the reference baselines' whole pipeline at toy size, from
//! collection through training (PyTorch, reading shards with python/torch_dataset.py) to
//! open- and closed-loop scores and the report.

use std::path::Path;
use std::process::Command;

use mvdata_tests::{binary, succeed, workspace_root};
use serde_json::Value;

const MODELS: [&str; 4] = ["physics-blind", "concat", "mvadapt", "naive-transfer"];
const GROUPS: [&str; 3] = ["train", "holdout", "sampled"];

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
fn the_quick_baselines_study_trains_scores_and_reports_every_model() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    let r = run_quick(&work);
    assert_eq!(r["quick"], true);

    // The dataset: 5 vehicles x 2 routes, every episode recorded; the samples the study read
    // through torch_dataset.py are those mvprep wrote.
    assert_eq!(r["dataset"]["episodes"], 10, "{}", r["dataset"]);
    assert_eq!(r["dataset"]["failed"], 0);
    let index: Value =
        serde_json::from_slice(&std::fs::read(work.join("shards/index.json")).unwrap()).unwrap();
    let stats: Value =
        serde_json::from_slice(&std::fs::read(work.join("shards/stats.json")).unwrap()).unwrap();
    for split in ["train", "val", "holdout"] {
        let samples = index["splits"][split]["samples"].as_u64().unwrap();
        assert!(samples > 0, "{split}");
        assert_eq!(r["dataset"]["samples"][split], samples, "{split}");
    }
    let train_samples = &index["splits"]["train"]["samples"];
    let lincoln = &stats["splits"]["train"]["per_vehicle"]["vehicle.lincoln.mkz_2017"]["samples"];
    assert!(
        lincoln.as_u64().unwrap() > 0,
        "{}",
        stats["splits"]["train"]
    );

    for name in MODELS {
        let m = &r["models"][name];
        let trained_on = if name == "naive-transfer" {
            lincoln
        } else {
            train_samples
        };
        assert_eq!(&m["training"]["samples"], trained_on, "{name}");
        // Training learns: the loss falls, and on val every model trained on every vehicle beats
        // standing still by far.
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
        for split in ["val", "holdout"] {
            let open = &m["open_loop"][split];
            let l1 = f(&open["l1_m"]);
            assert!(l1.is_finite() && l1 > 0.0, "{name} {split}: {open}");
            assert!(f(&open["fde_m"]) >= l1 * 0.5, "{name} {split}: {open}");
            let per_vehicle: u64 = open["vehicles"]
                .as_object()
                .unwrap()
                .values()
                .map(|v| v["samples"].as_u64().unwrap())
                .sum();
            assert_eq!(
                per_vehicle,
                index["splits"][split]["samples"].as_u64().unwrap()
            );
        }
        if name != "naive-transfer" {
            let l1 = f(&m["open_loop"]["val"]["l1_m"]);
            let still = f(&r["standstill_l1_m"]["val"]);
            assert!(
                l1 < 0.6 * still,
                "{name}: val L1 {l1} against standing still {still}"
            );
        }
        assert!(work.join(format!("models/{name}.pt")).is_file());
    }

    // Closed loop: every model (a TorchScript file driven by python/examples/torch_policy.py)
    // and the expert drove one route per group to its end, none failed.
    for name in MODELS.iter().copied().chain(["expert"]) {
        for group in GROUPS {
            let g = &r["closed_loop"][name][group];
            assert_eq!(g["episodes"], 1, "{name} {group}: {g}");
            assert_eq!(g["failed"], 0, "{name} {group}: {g}");
            let ds = f(&g["ds"]);
            assert!((0.0..=100.0).contains(&ds), "{name} {group}: {g}");
            assert!(f(&g["rc"]) > 0.0, "{name} {group}: {g}");
            // How each episode ended is kept (one end per episode).
            let ends = g["ends"].as_object().unwrap();
            assert_eq!(
                ends.values().map(|n| n.as_u64().unwrap()).sum::<u64>(),
                1,
                "{g}"
            );
        }
    }
    let expert = &r["closed_loop"]["expert"]["train"];
    assert!(f(&expert["rc"]) > 90.0, "{expert}");
    assert_eq!(expert["ends"]["completed"], 1, "{expert}");

    // Few-shot: fine-tuned on at most --max-frames truck samples of other episodes than those
    // it is measured on, and better there than before.
    let few = &r["few_shot"];
    let frames = few["frames"].as_u64().unwrap();
    assert!(frames > 0 && frames <= 40, "{few}");
    assert!(few["eval_samples"].as_u64().unwrap() > 0, "{few}");
    let (before, after) = (
        f(&few["open_loop_before"]["l1_m"]),
        f(&few["open_loop_after"]["l1_m"]),
    );
    assert!(after < before, "few-shot L1 {before} -> {after}");
    assert_eq!(
        r["closed_loop"]["mvadapt-few-shot"]["holdout"]["episodes"],
        1
    );

    // The answer and the report: the numbers of results.json, in tables, and the plots.
    let answer = &r["answer"]["mvadapt"];
    assert_eq!(
        answer["wins_open_loop"],
        f(&answer["holdout_l1_m"]) < f(&answer["physics_blind_holdout_l1_m"])
    );
    let report = std::fs::read_to_string(work.join("baselines.md")).unwrap();
    assert!(report.contains("## The answer"), "{report}");
    let mvadapt_val = format!(
        "{:.3}",
        f(&r["models"]["mvadapt"]["open_loop"]["val"]["l1_m"])
    );
    assert!(
        report.contains(&mvadapt_val),
        "{mvadapt_val} not in the report"
    );
    for plot in ["baselines-open-loop.svg", "baselines-closed-loop.svg"] {
        let svg = std::fs::read_to_string(work.join(plot)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{plot}"
        );
        assert!(svg.matches("<rect").count() > 10, "{plot}: no bars");
    }

    // A second run finds every stage done and writes the same results.
    let again = run_quick(&work);
    assert_eq!(again, r);

    // Training is reproducible from its seed in a new process, the initial weights included
    // (this torch seeds its generator at random when it starts).
    let open_loop_of_a_training = |out: &str| -> Value {
        let done = Command::new("/usr/bin/python3")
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
