//! Publication and locks across processes: a writer killed mid-file leaves only its own
//! temporary (never the published name), and two processes never hold a lock at once, a killed
//! holder's lock being released by the kernel. The child processes are this test binary run
//! again with `MVDATA_PUBLISH_CHILD` naming what it does.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::time::{Duration, Instant};

use mvdata_publish::{
    FileLock, is_temporary_of, remove_temporaries_of, temporary_file, write_atomic,
};

const CHILD: &str = "MVDATA_PUBLISH_CHILD";

/// Runs this binary's `child` test in a new process with `role`, arguments in the environment.
fn spawn(role: &str, args: &[&Path]) -> Child {
    let mut command = Command::new(std::env::current_exe().unwrap());
    command
        .args(["--exact", "child", "--test-threads", "1"])
        .stdout(std::process::Stdio::null())
        .env(CHILD, role);
    for (i, a) in args.iter().enumerate() {
        command.env(format!("{CHILD}_{i}"), a);
    }
    command.spawn().unwrap()
}

fn arg(i: usize) -> PathBuf {
    PathBuf::from(std::env::var_os(format!("{CHILD}_{i}")).unwrap())
}

fn wait_for(path: &Path) {
    let started = Instant::now();
    while !path.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "{} never came",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn append(path: &Path, line: &str) {
    use std::io::Write;
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .unwrap();
    writeln!(f, "{line}").unwrap();
}

/// What a child process does (a no-op in the parent's own test run).
#[test]
fn child() {
    let Ok(role) = std::env::var(CHILD) else {
        return;
    };
    match role.as_str() {
        // Half a file in a temporary, then wait to be killed.
        "writer" => {
            use std::io::Write;
            let mut tmp = temporary_file(&arg(0)).unwrap();
            tmp.write_all(b"half of an episode").unwrap();
            tmp.as_file().sync_all().unwrap();
            std::fs::write(arg(1), b"ready").unwrap();
            std::thread::sleep(Duration::from_secs(600));
        }
        // Take the lock, say so, hold it a moment, say so again, release it.
        "locker" => {
            let lock = FileLock::acquire(&arg(0)).unwrap();
            let me = std::process::id().to_string();
            append(&arg(1), &format!("{me} start"));
            std::thread::sleep(Duration::from_millis(300));
            append(&arg(1), &format!("{me} end"));
            drop(lock);
        }
        // Take the lock and wait to be killed holding it.
        "holder" => {
            let _lock = FileLock::acquire(&arg(0)).unwrap();
            std::fs::write(arg(1), b"holding").unwrap();
            std::thread::sleep(Duration::from_secs(600));
        }
        other => panic!("unknown child role {other}"),
    }
}

#[test]
fn a_killed_writer_leaves_only_its_temporary_which_is_found_and_removed() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("episode.mcap");
    let ready = dir.path().join("ready");
    let mut writer = spawn("writer", &[&path, &ready]);
    wait_for(&ready);
    writer.kill().unwrap();
    writer.wait().unwrap();
    assert!(!path.exists(), "a killed writer published its file");
    let left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "ready")
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    assert!(is_temporary_of(&left[0], "episode.mcap"), "{left:?}");
    assert_eq!(
        std::fs::read(dir.path().join(&left[0])).unwrap(),
        b"half of an episode"
    );
    // Another writer publishes beside it; the cleanup removes only the dead one's temporary.
    write_atomic(&path, b"a whole episode").unwrap();
    assert_eq!(remove_temporaries_of(&path).unwrap(), 1);
    assert_eq!(std::fs::read(&path).unwrap(), b"a whole episode");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn two_processes_never_hold_the_lock_at_once_and_a_killed_holder_releases_it() {
    let dir = tempfile::tempdir().unwrap();
    let lock = dir.path().join("town.lock");
    let log = dir.path().join("log");
    let a = spawn("locker", &[&lock, &log]);
    let b = spawn("locker", &[&lock, &log]);
    for mut child in [a, b] {
        assert!(child.wait().unwrap().success());
    }
    let lines: Vec<String> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(str::to_owned)
        .collect();
    assert_eq!(lines.len(), 4, "{lines:?}");
    // Each holder's start and end are next to each other: the other waited.
    for pair in lines.chunks(2) {
        let (first, second) = (&pair[0], &pair[1]);
        assert!(
            first.ends_with(" start") && second.ends_with(" end"),
            "{lines:?}"
        );
        assert_eq!(
            first.split(' ').next(),
            second.split(' ').next(),
            "{lines:?}"
        );
    }

    let holding = dir.path().join("holding");
    let mut holder = spawn("holder", &[&lock, &holding]);
    wait_for(&holding);
    holder.kill().unwrap();
    holder.wait().unwrap();
    let started = Instant::now();
    let _mine = FileLock::acquire(&lock).unwrap();
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "the dead holder's lock was kept"
    );
}
