//! Snapshots of every `--help` of `mvprep` (`tests/snapshots/`); a change to one shows in
//! review. `MVDATA_UPDATE_SNAPSHOTS=1 cargo test` rewrites them.

use std::path::PathBuf;
use std::process::Command;

use mvdata_tests::{check_snapshot, subcommands};

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_mvprep"))
        .args(args)
        .arg("--help")
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?} --help failed");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn every_help_text_is_as_reviewed() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let top = help(&[]);
    let commands = subcommands(&top);
    assert_eq!(commands, ["shards", "export", "rerun"]);
    check_snapshot(&dir, "mvprep", &top);
    for command in commands {
        check_snapshot(&dir, &format!("mvprep-{command}"), &help(&[&command]));
    }
}
