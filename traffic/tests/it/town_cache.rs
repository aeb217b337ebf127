//! The town cache under concurrency and damage: one generator per town, identical bytes for
//! every caller, and a cached file that is not a complete net is made again.

use std::path::Path;
use std::sync::{Arc, Barrier};

use mvdata_traffic::{Town, TownSpec};

/// Large enough that netgenerate takes a while (so concurrent callers overlap).
fn town() -> Town {
    Town::Generated(TownSpec::Grid {
        junctions: 9,
        block_m: 80.0,
        lanes: 2,
    })
}

/// The town generated alone into a fresh cache: the bytes every other way must give.
fn reference_bytes() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::read(town().net_file(dir.path()).unwrap()).unwrap()
}

/// The names in a cache directory other than the published net and its lock file.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".net.xml") && !n.ends_with(".net.xml.lock"))
        .collect()
}

#[test]
fn the_same_town_from_8_threads_is_one_file_with_the_same_bytes() {
    let reference = reference_bytes();
    let dir = tempfile::tempdir().unwrap();
    let start = Arc::new(Barrier::new(8));
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|_| {
                let start = start.clone();
                let cache = dir.path();
                s.spawn(move || {
                    start.wait();
                    let path = town().net_file(cache)?;
                    Ok::<_, mvdata_traffic::TrafficError>((path.clone(), std::fs::read(path)))
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let first_path = results[0].as_ref().unwrap().0.clone();
    for result in results {
        let (path, bytes) = result.expect("every thread gets the town");
        assert_eq!(path, first_path);
        assert!(bytes.unwrap() == reference, "a caller saw other bytes");
    }
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn a_damaged_cache_file_is_detected_and_generated_again() {
    let reference = reference_bytes();
    let dir = tempfile::tempdir().unwrap();
    let path = town().net_file(dir.path()).unwrap();
    // Cut mid-file (as a crash of an old, non-atomic writer would), emptied, or not a net.
    let damages: [&[u8]; 3] = [&reference[..reference.len() / 2], b"", b"<routes></routes>"];
    for damaged in damages {
        std::fs::write(&path, damaged).unwrap();
        assert_eq!(town().net_file(dir.path()).unwrap(), path);
        assert!(
            std::fs::read(&path).unwrap() == reference,
            "not regenerated"
        );
    }
    // A complete cached file is used as it is, not made again.
    let modified = std::fs::metadata(&path).unwrap().modified().unwrap();
    town().net_file(dir.path()).unwrap();
    assert_eq!(
        std::fs::metadata(&path).unwrap().modified().unwrap(),
        modified
    );
}

#[test]
fn temporary_files_left_by_a_killed_generator_are_removed_by_the_next() {
    let dir = tempfile::tempdir().unwrap();
    let name = format!("{}.net.xml", town().name());
    let stale = dir.path().join(format!(".{name}.k1ll3d.partial"));
    std::fs::write(&stale, b"<net>").unwrap();
    let path = town().net_file(dir.path()).unwrap();
    assert!(path.ends_with(&name));
    assert!(!stale.exists());
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}
