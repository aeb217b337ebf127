//! The cluster path on a real Slurm: scripts/slurm-local.sh starts a single-node cluster
//! (munged, slurmctld, slurmd from Debian's packages); docs/distributed.md's job array, changed
//! only in paths and sizes, runs a plan's two shards; one array task is requeued mid-run and
//! its `--resume` finishes it; the parts read as one dataset and merge to the bytes of a
//! one-machine run of the plan.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use mvdata_tests::{
    binary, episode_hashes, manifest, mvcollect, succeed, vehicle_file, workspace_root,
};
use serde_json::Value;

/// A running single-node cluster; stopped (every job cancelled) when dropped, also when a
/// check fails.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let out = succeed(
            Command::new(workspace_root().join("scripts/slurm-local.sh"))
                .arg("start")
                .arg(dir),
        );
        let conf = PathBuf::from(String::from_utf8(out.stdout).unwrap().trim());
        Cluster {
            dir: dir.to_path_buf(),
            conf,
        }
    }

    /// A Slurm client command of this cluster.
    fn command(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    fn run(&self, program: &str, args: &[&str]) -> String {
        String::from_utf8(succeed(self.command(program).args(args)).stdout).unwrap()
    }

    /// States of the job's array tasks (`JOBID_TASK STATE`), empty once all have ended.
    fn tasks(&self, job: &str) -> Vec<String> {
        self.run("squeue", &["-h", "-j", job, "-o", "%i %T"])
            .lines()
            .map(str::to_owned)
            .collect()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(workspace_root().join("scripts/slurm-local.sh"))
            .arg("stop")
            .arg(&self.dir)
            .status();
    }
}

/// The job array of docs/distributed.md with its paths and sizes for this test: 2 tasks of 1
/// CPU, the parts under `parts`. Each replaced text must be in the docs, so the test runs what
/// the docs show.
fn job_script(parts: &Path) -> String {
    let doc = std::fs::read_to_string(workspace_root().join("docs/distributed.md")).unwrap();
    let section = doc
        .split("## Slurm job array")
        .nth(1)
        .expect("docs/distributed.md has its Slurm section");
    let mut script = section
        .split("```sh\n")
        .nth(1)
        .and_then(|s| s.split("```").next())
        .expect("the section shows the job script")
        .to_owned();
    for (from, to) in [
        ("--array=0-63", "--array=0-1".to_owned()),
        ("--cpus-per-task=8", "--cpus-per-task=1".to_owned()),
        ("--mem=16G", "--mem=1G".to_owned()),
        ("/scratch/$USER/mvdata", parts.display().to_string()),
        ("/64", "/2".to_owned()),
    ] {
        assert!(
            script.contains(from),
            "`{from}` not in the docs' job script"
        );
        script = script.replace(from, &to);
    }
    script
}

#[test]
fn the_docs_job_array_runs_on_slurm_and_a_requeued_task_resumes_to_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    // 4 episodes: 2 per array task, recorded one after the other (one CPU per task).
    let vehicles = vehicle_file(
        dir,
        "vehicles.toml",
        &[
            "vehicle.lincoln.mkz_2017",
            "vehicle.carlamotors.firetruck",
            "vehicle.micro.microlino",
            "vehicle.tesla.model3",
        ],
    );
    let world = [
        "--routes",
        "1",
        "--route-length-m",
        "60",
        "--traffic",
        "30",
        "--seed",
        "6",
    ];
    let mut args = vec!["plan", "--vehicle-set", vehicles.as_str()];
    args.extend(world);
    let (code, plan, stderr) = mvcollect(&args);
    assert_eq!(code, Some(0), "{stderr}");
    std::fs::write(dir.join("jobs.jsonl"), &plan).unwrap();
    let script = dir.join("mvcollect.sbatch");
    std::fs::write(&script, job_script(dir)).unwrap();

    let cluster = Cluster::start(&dir.join("slurm"));
    let bin_dir = binary("mvdata-collector", "mvcollect")
        .parent()
        .unwrap()
        .to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // sbatch hands the job this environment (PATH with mvcollect, SUMO_HOME) and this working
    // directory (where jobs.jsonl is).
    let submitted = succeed(
        cluster
            .command("sbatch")
            .args(["--parsable", "--open-mode=append", "--output"])
            .arg(dir.join("slurm-%A_%a.out"))
            .arg(&script)
            .current_dir(dir)
            .env("PATH", &path),
    );
    let job = String::from_utf8(submitted.stdout).unwrap();
    let job = job.trim().split(';').next().unwrap().to_owned();

    // Task 1 is requeued once its first episode is in its manifest: mid-way through its second.
    let part1 = dir.join("part-1");
    let started = Instant::now();
    while manifest_lines(&part1) == 0 {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "task 1 recorded nothing: {:?}",
            cluster.tasks(&job)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let task = format!("{job}_1");
    cluster.run("scontrol", &["requeue", &task]);
    // Slurm starts a requeued job again after about two minutes (its slurmd refuses a job it
    // killed moments ago), the test waits for that as a cluster user would.
    let started = Instant::now();
    while !cluster.tasks(&job).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(600),
            "the array did not finish: {:?}",
            cluster.tasks(&job)
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let log1 = std::fs::read_to_string(dir.join(format!("slurm-{job}_1.out"))).unwrap();
    assert!(
        log1.contains("2 of 2 episodes recorded (1 kept from a previous run), 0 failed"),
        "task 1 did not resume with its first episode kept: {log1}"
    );
    let restarts = cluster.run("scontrol", &["show", "job", &task]);
    assert!(restarts.contains("Restarts=1"), "{restarts}");

    // The reference: the same plan on one machine.
    let one = dir.join("one");
    let (code, _, stderr) = mvcollect(&[
        "run",
        "--plan",
        dir.join("jobs.jsonl").to_str().unwrap(),
        "--out",
        one.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code, Some(0), "{stderr}");

    // mvprep reads the two parts as one dataset.
    let part0 = dir.join("part-0");
    let shards = |inputs: &[&Path], out: &Path| -> Value {
        succeed(
            Command::new(binary("mvdata-preprocess", "mvprep"))
                .arg("shards")
                .args(inputs)
                .arg("-o")
                .arg(out),
        );
        serde_json::from_slice(&std::fs::read(out.join("index.json")).unwrap()).unwrap()
    };
    let from_parts = shards(&[&part0, &part1], &dir.join("shards-parts"));
    let from_one = shards(&[&one], &dir.join("shards-one"));
    let totals = |index: &Value, key: &str| -> u64 {
        let splits = index["splits"].as_object().unwrap();
        splits.values().map(|s| s[key].as_u64().unwrap()).sum()
    };
    for key in ["samples", "episodes"] {
        assert!(totals(&from_one, key) > 0, "{from_one}");
        assert_eq!(totals(&from_parts, key), totals(&from_one, key), "{key}");
    }

    // Merged, the parts are the one-machine run byte for byte.
    let merged = dir.join("merged");
    let (code, _, stderr) = mvcollect(&[
        "merge",
        part0.to_str().unwrap(),
        part1.to_str().unwrap(),
        "-o",
        merged.to_str().unwrap(),
        "--move",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(manifest(&merged).len(), 4);
    for file in ["manifest.jsonl", "run.json"] {
        assert_eq!(
            std::fs::read(merged.join(file)).unwrap(),
            std::fs::read(one.join(file)).unwrap(),
            "{file}"
        );
    }
    assert_eq!(episode_hashes(&merged), episode_hashes(&one));
    drop(cluster);
}

fn manifest_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("manifest.jsonl"))
        .map(|t| t.lines().filter(|l| !l.trim().is_empty()).count())
        .unwrap_or(0)
}
