//! Snapshots of every `--help` of `mvprep` (`tests/snapshots/`); a change to one shows in
//! review. `MVDATA_UPDATE_SNAPSHOTS=1 cargo test` rewrites them.

use std::path::{Path, PathBuf};

use mvdata_tests::{check_snapshot, help_of, subcommands};

fn help(args: &[&str]) -> String {
    help_of(Path::new(env!("CARGO_BIN_EXE_mvprep")), args)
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
