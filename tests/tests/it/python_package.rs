//! The `mvdata` Python package (python/): lint and type clean, no `sys.path` edits anywhere, a
//! wheel that installs into a fresh venv, and in that venv the package's checks on real shards,
//! the README's snippet and docs/shards.md's training loop, run as written.

use std::ffi::OsStr;
use std::path::Path;
use std::process::Command;

use mvdata_tests::{
    collect_short, mvprep, python, stderr_of, succeed, torch_python, workspace_root,
};

/// The Python files of the repository that the project's own code runs.
fn python_files() -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack: Vec<_> = ["python", "baselines", "tests/python", "scripts"]
        .iter()
        .map(|d| workspace_root().join(d))
        .collect();
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                if !["work", "work-quick", "__pycache__", "build", "dist"].contains(&name.as_str())
                    && !name.ends_with(".egg-info")
                {
                    stack.push(path);
                }
            } else if name.ends_with(".py") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// The calls that edit Python's import path (spelt in two halves, so that a grep of the
/// repository for them finds none here).
const PATH_EDITS: [&str; 2] = [
    concat!("sys.path", ".insert"),
    concat!("sys.path", ".append"),
];

/// The lines of `text` that edit Python's import path.
fn path_edits(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| PATH_EDITS.iter().any(|edit| l.contains(edit)))
        .collect()
}

#[test]
fn no_python_file_edits_the_import_path_and_the_rule_catches_one() {
    let files = python_files();
    assert!(files.len() > 30, "found only {} Python files", files.len());
    let offending: Vec<String> = files
        .iter()
        .flat_map(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            path_edits(&text)
                .into_iter()
                .map(|l| format!("{}: {}", f.display(), l.trim()))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(
        offending.is_empty(),
        "import the installed package instead: {offending:#?}"
    );
    let planted = format!("import sys\n{}(0, 'python')\n", PATH_EDITS[0]);
    assert_eq!(
        path_edits(&planted),
        [format!("{}(0, 'python')", PATH_EDITS[0])]
    );
}

#[test]
fn the_python_side_is_ruff_and_mypy_clean() {
    let root = workspace_root();
    let ruff = Command::new(root.join(".venv/bin/ruff"))
        .current_dir(root)
        .args(["check", "--no-cache", "."])
        .output()
        .expect("running ruff (scripts/bootstrap.sh --test installs it)");
    assert!(
        ruff.status.success(),
        "ruff: {}{}",
        String::from_utf8_lossy(&ruff.stdout),
        stderr_of(&ruff)
    );
    // Strict mypy against the torch venv: the package's public API typed, torch's types included.
    let mypy = Command::new(python())
        .current_dir(root)
        .args([
            "-m",
            "mypy",
            "--no-incremental",
            "--config-file",
            "python/pyproject.toml",
        ])
        .arg("--python-executable")
        .arg(torch_python())
        .arg("python/src")
        .output()
        .unwrap();
    assert!(
        mypy.status.success(),
        "mypy: {}{}",
        String::from_utf8_lossy(&mypy.stdout),
        stderr_of(&mypy)
    );
}

/// The first ```python block after `marker` in a Markdown file.
fn python_block(markdown: &Path, marker: &str) -> String {
    let text = std::fs::read_to_string(markdown).unwrap();
    let after = &text[text
        .find(marker)
        .unwrap_or_else(|| panic!("{}: no {marker:?}", markdown.display()))..];
    let start = after.find("```python\n").expect("a python block") + "```python\n".len();
    let end = after[start..].find("```").unwrap();
    after[start..start + end].to_string()
}

#[test]
fn a_fresh_venv_installs_the_wheel_and_the_docs_python_runs_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let data = collect_short(
        dir.path(),
        &[
            "vehicle.lincoln.mkz_2017",
            "vehicle.audi.tt",
            "vehicle.carlamotors.firetruck",
        ],
        "2",
    );
    let shards = dir.path().join("shards");
    let out = mvprep(&[
        OsStr::new("shards"),
        data.as_os_str(),
        OsStr::new("-o"),
        shards.as_os_str(),
    ]);
    assert!(out.status.success(), "{}", stderr_of(&out));

    // The wheel, built from a copy of python/ (the build writes beside the sources).
    let source = dir.path().join("python-src");
    succeed(
        Command::new("cp")
            .arg("-r")
            .arg(workspace_root().join("python"))
            .arg(&source),
    );
    let wheels = dir.path().join("wheels");
    succeed(
        Command::new(python())
            .args(["-m", "build", "--wheel", "--no-isolation", "--outdir"])
            .arg(&wheels)
            .arg(&source),
    );
    let wheel = std::fs::read_dir(&wheels)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "whl"))
        .expect("a wheel");
    assert!(
        wheel
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("mvdata-0.1.0-py3-none-any")
    );

    // A fresh venv on the system Python, which has Debian's torch: pip installs the wheel with
    // its `torch` and `jpeg` extras from what is there and the registry.
    let venv = dir.path().join("venv");
    succeed(
        Command::new("/usr/bin/python3")
            .args(["-m", "venv", "--system-site-packages"])
            .arg(&venv),
    );
    let venv_python = venv.join("bin/python");
    succeed(
        Command::new(&venv_python)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
            ])
            .arg(format!("{}[torch,jpeg]", wheel.display())),
    );

    // The package's checks on these shards, from outside the repository.
    let report = succeed(
        Command::new(&venv_python)
            .current_dir(dir.path())
            .env("OPENBLAS_NUM_THREADS", "1")
            .arg(workspace_root().join("tests/python/check_package.py"))
            .arg(&shards),
    );
    let report: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    assert_eq!(report["rgb"], serde_json::json!([256, 1024, 3]), "{report}");
    assert_eq!(report["fastest_decoder"], "simplejpeg", "{report}");
    assert!(
        report["decoder_mean_diff"].as_f64().unwrap() < 1.0,
        "{report}"
    );

    // The README's snippet and docs/shards.md's training loop, in the directory that has shards/.
    let readme = python_block(&workspace_root().join("README.md"), "pip install ./python");
    let snippet = succeed(
        Command::new(&venv_python)
            .current_dir(dir.path())
            .arg("-c")
            .arg(format!(
                "{readme}\nprint(len(ds), s['waypoints'].shape, s['physics'].shape)"
            )),
    );
    let printed = String::from_utf8_lossy(&snippet.stdout).into_owned();
    assert!(printed.contains("(8, 2)"), "{printed}");

    let training = python_block(
        &workspace_root().join("docs/shards.md"),
        "## Training with PyTorch",
    );
    assert!(
        training.lines().filter(|l| !l.trim().is_empty()).count() <= 16,
        "the training loop is meant to be short:\n{training}"
    );
    let trained = succeed(
        Command::new(&venv_python)
            .current_dir(dir.path())
            .env("OPENBLAS_NUM_THREADS", "1")
            .arg("-c")
            .arg(&training),
    );
    // It prints one line per epoch: `epoch E: L1 X m`, and the model learns.
    let losses: Vec<f64> = String::from_utf8_lossy(&trained.stdout)
        .lines()
        .filter_map(|l| l.split("L1 ").nth(1)?.trim_end_matches(" m").parse().ok())
        .collect();
    assert!(
        losses.len() >= 2,
        "{}",
        String::from_utf8_lossy(&trained.stdout)
    );
    assert!(losses.iter().all(|l| l.is_finite()), "{losses:?}");
    assert!(
        losses.last() < losses.first(),
        "the loss did not fall: {losses:?}"
    );
}
