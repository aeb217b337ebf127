//! `mvcollect town` and a town cache shared by processes: concurrent generators of one town
//! agree byte for byte, and a killed generator leaves nothing that looks complete and no lock
//! that blocks the next.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn town(size: &str, cache: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_mvcollect"));
    cmd.args(["town", "--town-size", size, "--town-cache"])
        .arg(cache)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    cmd
}

/// Waits for `mvcollect town`; returns the net path it printed.
fn finish(child: Child) -> PathBuf {
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
}

fn reference(size: &str) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::read(finish(town(size, dir.path()).spawn().unwrap())).unwrap()
}

#[test]
fn the_same_town_from_4_processes_at_once_gives_identical_bytes() {
    let expected = reference("9");
    let dir = tempfile::tempdir().unwrap();
    let children: Vec<Child> = (0..4)
        .map(|_| town("9", dir.path()).spawn().unwrap())
        .collect();
    let paths: Vec<PathBuf> = children.into_iter().map(finish).collect();
    for path in &paths {
        assert_eq!(path, &paths[0]);
    }
    assert!(std::fs::read(&paths[0]).unwrap() == expected);
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "the net and its lock file only: {names:?}");
}

#[test]
fn a_generator_killed_mid_write_leaves_no_file_that_looks_complete() {
    // A 20 x 20 grid: netgenerate takes seconds, so early kills land mid-generation.
    let expected = reference("20");
    let mut killed_before_publication = 0;
    for delay_ms in [50, 300, 800, 1500] {
        let dir = tempfile::tempdir().unwrap();
        let mut child = town("20", dir.path()).spawn().unwrap();
        std::thread::sleep(Duration::from_millis(delay_ms));
        child.kill().unwrap();
        child.wait().unwrap();
        let nets: Vec<PathBuf> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.to_string_lossy().ends_with(".net.xml"))
            .collect();
        match nets.as_slice() {
            [] => killed_before_publication += 1,
            [net] => assert!(
                std::fs::read(net).unwrap() == expected,
                "killed after {delay_ms} ms: a published net that is not complete"
            ),
            more => panic!("{more:?}"),
        }
        // Its lock died with it: the next generator runs and finishes.
        let net = finish(town("20", dir.path()).spawn().unwrap());
        assert!(std::fs::read(net).unwrap() == expected);
    }
    assert!(
        killed_before_publication > 0,
        "no kill landed before the net was published"
    );
}
