//! The benchmark command works end to end (a smoke run at tiny sizes; figures are not checked,
//! tests never assert speed).

use std::process::Command;

use mvdata_tests::{without_test_process_env, workspace_root};

#[test]
fn the_benchmark_command_writes_its_table() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    // This test's own profile: the binaries the other tests use, nothing built again.
    let profile = if cfg!(debug_assertions) {
        "dev"
    } else {
        "release"
    };
    let out = without_test_process_env(&mut Command::new("bash"))
        .arg(workspace_root().join("scripts/bench.sh"))
        .env("MVDATA_BENCH_PROFILE", profile)
        .args(["--smoke", "--work"])
        .arg(&work)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = std::fs::read_to_string(work.join("performance.md")).unwrap();
    for row in [
        "policy protocol overhead per step",
        "collection: recorded 4 Hz frames per second, 1 worker",
        "collection: 2 workers on 2 cores",
        "collection: frames per second per core, every core busy",
        "collection per recorded frame: MCAP writing (zstd)",
        "MCAP writing per core",
        "mvprep shards, 1 thread: input MB/s",
        "mvprep shards vs the Python pipeline",
        "the zstd work of both pipelines alone",
        "mvprep shards, 2 threads: input MB/s",
        "mvprep export --format transfuser, 1 thread",
        "mvprep rerun: an episode to .rrd",
        "Python reader (mvdata.shards), 1 thread: samples read at random",
        "Python reader with the camera decoded (simplejpeg, the fastest installed)",
        "Python reader with the camera decoded (pillow)",
        "PyTorch DataLoader over mvdata.torch.MVDataset (camera decoded, batches of 32), 2 workers",
        "peak memory (max RSS): mvprep, 1 thread",
    ] {
        assert!(table.contains(row), "row `{row}` missing:\n{table}");
    }
    // Every row has a figure: no empty cells in the figure column.
    for line in table
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| measured") && !l.starts_with("| ---"))
    {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        assert!(cells.len() >= 5 && !cells[2].is_empty(), "{line}");
    }
    assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), table.trim());
}
