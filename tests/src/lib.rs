//! Helpers shared by the end-to-end tests (the tests live in `tests/it/`): finding the
//! workspace's binaries, running `mvcollect` and `mvprep`, short collections.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root.
pub fn workspace_root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
}

/// Clears, for a command that runs cargo, the variables cargo set for this test process
/// (`CARGO_MANIFEST_DIR`, `CARGO_PKG_*`, ...). A build script that reads one (ring's reads
/// `CARGO_MANIFEST_DIR`) would see it changed, and that build and the next `cargo test` would
/// each rebuild it and everything above it (the Rerun crates: 36 s of every warm test run).
pub fn without_test_process_env(command: &mut Command) -> &mut Command {
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy();
        if key.starts_with("CARGO_") && !matches!(&*key, "CARGO_HOME" | "CARGO_TARGET_DIR") {
            command.env_remove(&*key);
        }
    }
    command
}

/// Path to a workspace binary of the same profile as this test.
///
/// `cargo test --workspace` (scripts/test.sh) builds every binary first, with the test build's
/// features, because the collector's and preprocess's own integration tests need theirs; this
/// only finds it. A binary older than the sources it is built from is refused with the command
/// that rebuilds it, so a test never runs a stale one.
pub fn binary(package: &str, name: &str) -> PathBuf {
    let release = !cfg!(debug_assertions);
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("target"));
    let path = target
        .join(if release { "release" } else { "debug" })
        .join(name);
    let rebuild = format!(
        "cargo build --workspace --bins --all-features{}",
        if release { " --release" } else { "" }
    );
    assert!(
        path.is_file(),
        "{package} has no binary {} (run `{rebuild}`, or the whole test suite)",
        path.display()
    );
    if let Some(newer) = newer_source(&path) {
        panic!(
            "{} is older than {} (the sources cargo built it from): run `{rebuild}` (or the whole test suite)",
            path.display(),
            newer.display()
        );
    }
    path
}

/// A source file newer than the binary at `path`, from the dep-info cargo wrote for it.
///
/// `cargo build` writes `NAME.d` next to the binary: every file it was built from, the
/// libraries' sources included (scripts/test.sh runs it after the test build; it builds
/// nothing then). A binary only `cargo test` built has just rustc's dep-info in `deps/`, found
/// as the file the binary is a hard link of: the binary's own sources, not its libraries'.
fn newer_source(path: &Path) -> Option<PathBuf> {
    let built = std::fs::metadata(path).and_then(|m| m.modified()).ok()?;
    let dep_info = dep_info_of(path).unwrap_or_else(|| {
        panic!(
            "{} has no dep-info (no {}.d, and no file in deps/ it is a link of): run `cargo build --workspace --bins --all-features`",
            path.display(),
            path.display()
        )
    });
    let text = std::fs::read_to_string(&dep_info)
        .unwrap_or_else(|e| panic!("{}: {e}", dep_info.display()));
    // The first rule's targets end at `: `; rustc's dep-info names sources relative to the
    // workspace root. Spaces inside a path are escaped as `\ `.
    let (_, sources) = text.lines().next()?.split_once(": ")?;
    let sources = sources.replace("\\ ", "\u{0}");
    sources
        .split_whitespace()
        .map(|s| workspace_root().join(s.replace('\u{0}', " ")))
        .find(|source| {
            std::fs::metadata(source)
                .and_then(|m| m.modified())
                .is_ok_and(|modified| modified > built)
        })
}

/// The dep-info file of the binary at `path`: cargo's `NAME.d` beside it, or else rustc's
/// `deps/NAME-HASH.d` of the `deps/NAME-HASH` it is a hard link of.
fn dep_info_of(path: &Path) -> Option<PathBuf> {
    use std::os::unix::fs::MetadataExt;
    let mut cargo_dep_info = path.as_os_str().to_owned();
    cargo_dep_info.push(".d");
    let cargo_dep_info = PathBuf::from(cargo_dep_info);
    if cargo_dep_info.is_file() {
        return Some(cargo_dep_info);
    }
    let inode = std::fs::metadata(path).ok()?.ino();
    let name = path.file_name()?.to_str()?;
    let deps = path.parent()?.join("deps");
    std::fs::read_dir(&deps)
        .ok()?
        .filter_map(Result::ok)
        .find(|entry| {
            let file = entry.file_name();
            let file = file.to_string_lossy();
            file.strip_prefix(name)
                .is_some_and(|rest| rest.starts_with('-') && !rest.contains('.'))
                && entry.metadata().is_ok_and(|m| m.ino() == inode)
        })
        .map(|entry| {
            let mut dep_info = entry.path().into_os_string();
            dep_info.push(".d");
            PathBuf::from(dep_info)
        })
}

/// Runs a command to its end and asserts that it succeeded (the assertion shows its stderr);
/// returns its output.
pub fn succeed(command: &mut Command) -> std::process::Output {
    let out = command
        .output()
        .unwrap_or_else(|e| panic!("running {command:?}: {e}"));
    assert!(
        out.status.success(),
        "{command:?} failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// The project venv's Python (made by scripts/bootstrap.sh), for the independent readers.
pub fn python() -> PathBuf {
    workspace_root().join(".venv").join("bin").join("python")
}

/// The torch venv's Python (scripts/bootstrap.sh --torch): Debian's CPU PyTorch and the
/// `mvdata` package with its `torch` extra, for the torch example and the baselines.
pub fn torch_python() -> PathBuf {
    workspace_root()
        .join(".venv-torch")
        .join("bin")
        .join("python")
}

/// Runs `mvprep` with arguments to its end; returns its output (status, stdout, stderr).
pub fn mvprep<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> std::process::Output {
    Command::new(binary("mvdata-preprocess", "mvprep"))
        .args(args)
        .output()
        .expect("running mvprep")
}

/// The stderr of a finished command, as text.
pub fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Runs `mvcollect` with arguments; returns (exit code, stdout, stderr).
pub fn mvcollect(args: &[&str]) -> (Option<i32>, String, String) {
    mvcollect_with_env(args, &[])
}

/// [`mvcollect`] with extra environment variables.
pub fn mvcollect_with_env(args: &[&str], env: &[(&str, &str)]) -> (Option<i32>, String, String) {
    let out = Command::new(binary("mvdata-collector", "mvcollect"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("running mvcollect");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The episode files of an output directory with their SHA-256, from its manifest.
pub fn episode_hashes(out: &Path) -> std::collections::BTreeMap<String, String> {
    let text = std::fs::read_to_string(out.join("manifest.jsonl")).expect("a manifest");
    text.lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("a JSON line");
            (
                v["episode"].as_str().unwrap().to_owned(),
                v["sha256"].as_str().unwrap().to_owned(),
            )
        })
        .collect()
}

/// A vehicle file holding the catalogue cars with these ids; returns its path.
pub fn vehicle_file(dir: &Path, name: &str, ids: &[&str]) -> String {
    let profiles: Vec<_> = mvdata_schemas::catalogue()
        .iter()
        .filter(|p| ids.contains(&p.id.as_str()))
        .cloned()
        .collect();
    let path = dir.join(name);
    std::fs::write(&path, mvdata_schemas::catalogue::to_toml(&profiles))
        .expect("writing the vehicle file");
    path.to_string_lossy().into_owned()
}

/// Size and SHA-256 (hex) of a file, computed here independently of the code under test.
pub fn sha256_file(path: &Path) -> (u64, String) {
    use sha2::Digest;
    let bytes = std::fs::read(path).expect("reading the file");
    let digest = sha2::Sha256::digest(&bytes);
    (
        bytes.len() as u64,
        digest.iter().map(|b| format!("{b:02x}")).collect(),
    )
}

/// Half-written episode files (`*.partial`) left in an output directory.
pub fn partial_files(out: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(out.join("episodes"))
        .map(|dir| {
            dir.flatten()
                .map(|e| e.path())
                .filter(|p| p.to_string_lossy().ends_with(".partial"))
                .collect()
        })
        .unwrap_or_default()
}

/// The lines of an output directory's manifest.
pub fn manifest(out: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(out.join("manifest.jsonl"))
        .expect("a manifest")
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect()
}

/// World options of the short collections the tests record: one 60 m route, 30 background
/// vehicles, quiet.
pub fn short_world(seed: &'static str) -> [&'static str; 9] {
    [
        "--routes",
        "1",
        "--route-length-m",
        "60",
        "--traffic",
        "30",
        "--seed",
        seed,
        "--quiet",
    ]
}

/// Records a short collection (`short_world(seed)`) of these catalogue vehicles into
/// `dir/data`; returns that output directory.
pub fn collect_short(dir: &Path, ids: &[&str], seed: &'static str) -> PathBuf {
    collect_short_with(dir, ids, seed, &[])
}

/// `collect_short` with more options of mvcollect.
pub fn collect_short_with(dir: &Path, ids: &[&str], seed: &'static str, extra: &[&str]) -> PathBuf {
    let vehicles = vehicle_file(dir, "vehicles.toml", ids);
    let out = dir.join("data");
    let out_arg = out.to_string_lossy().into_owned();
    let mut args = vec![
        "--vehicle-set",
        vehicles.as_str(),
        "--out",
        out_arg.as_str(),
    ];
    args.extend(short_world(seed));
    args.extend(extra);
    let (code, _, stderr) = mvcollect(&args);
    assert_eq!(code, Some(0), "{stderr}");
    out
}

/// SUMO's home: `SUMO_HOME` (scripts/test.sh sets it), else the project venv's.
pub fn sumo_home() -> PathBuf {
    if let Some(home) = std::env::var_os("SUMO_HOME") {
        return PathBuf::from(home);
    }
    let out = succeed(&mut Command::new(
        workspace_root().join("scripts/sumo-home.sh"),
    ));
    PathBuf::from(String::from_utf8(out.stdout).unwrap().trim())
}

/// Compares `text` with the reviewed snapshot `dir/NAME.txt`; `MVDATA_UPDATE_SNAPSHOTS=1`
/// writes it instead. A change to what users read (a `--help`, a summary table) then shows in
/// review as a change to the snapshot.
pub fn check_snapshot(dir: &Path, name: &str, text: &str) {
    let path = dir.join(format!("{name}.txt"));
    if std::env::var_os("MVDATA_UPDATE_SNAPSHOTS").is_some() {
        std::fs::create_dir_all(dir).expect("creating the snapshot directory");
        std::fs::write(&path, text).expect("writing the snapshot");
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (MVDATA_UPDATE_SNAPSHOTS=1 writes it)",
            path.display()
        )
    });
    assert!(
        expected == text,
        "{} differs (MVDATA_UPDATE_SNAPSHOTS=1 rewrites it):\n--- expected\n{expected}\n--- got\n{text}",
        path.display()
    );
}

/// What `EXE ARGS --help` prints.
pub fn help_of(exe: &Path, args: &[&str]) -> String {
    let out = Command::new(exe)
        .args(args)
        .arg("--help")
        .output()
        .unwrap_or_else(|e| panic!("running {}: {e}", exe.display()));
    assert!(
        out.status.success(),
        "{} {args:?} --help failed",
        exe.display()
    );
    String::from_utf8(out.stdout).expect("help is text")
}

/// The subcommands a clap help text lists under `Commands:` (without `help`).
pub fn subcommands(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_owned)
        .collect()
}

/// A PNG's (width, height) and how many of its pixels are neither white nor grey (drawn in
/// colour); panics if the file is not a readable PNG.
pub fn png_colour_pixels(path: &Path) -> ((u32, u32), usize) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut pixels = vec![0; reader.output_buffer_size().expect("a PNG of sane size")];
    let info = reader
        .next_frame(&mut pixels)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let channels = info.color_type.samples();
    let coloured = pixels[..info.buffer_size()]
        .chunks(channels)
        .filter(|p| channels >= 3 && (p[0].abs_diff(p[1]) > 40 || p[1].abs_diff(p[2]) > 40))
        .count();
    ((info.width, info.height), coloured)
}
