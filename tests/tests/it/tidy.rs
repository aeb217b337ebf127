//! The invariants of docs/ARCHITECTURE.md, checked on the workspace's sources (rust-analyzer's
//! "tidy" tests): `unsafe` only in the named places, `anyhow` only in the named modules, no
//! topic-name literal outside `schemas` and tests, no import that runs up a layer, a module doc
//! at the top of every source file. Each rule is also shown to fail on a planted violation.

use std::collections::BTreeSet;
use std::path::Path;

use mvdata_schemas::topics::Topic;
use mvdata_tests::workspace_root;

/// One source file: its path from the workspace root and its text.
struct Source {
    path: String,
    text: String,
}

fn source(path: &str, text: &str) -> Source {
    Source {
        path: path.into(),
        text: text.into(),
    }
}

/// Where `unsafe` may be written (ARCHITECTURE.md, "Invariants").
const UNSAFE_ALLOWED: [&str; 2] = ["traffic/src/ffi.rs", "collector/src/bin/mvcollect/main.rs"];

/// Where `anyhow` may be used: the binaries and the command runners they call.
const ANYHOW_ALLOWED: [&str; 13] = [
    "collector/src/bin/",
    "preprocess/src/bin/",
    "collector/src/cli.rs",
    "preprocess/src/cli.rs",
    "collector/src/evaluation.rs",
    "collector/src/render.rs",
    "collector/src/vehicles.rs",
    "collector/src/collect/scheduler.rs",
    "collector/src/policy/pool.rs",
    "collector/src/policy/worker.rs",
    "preprocess/src/prep.rs",
    "preprocess/src/batch.rs",
    "preprocess/src/select.rs",
];
/// ... the export's runner, and the examples (programs, as the binaries are).
const ANYHOW_ALLOWED_ALSO: [&str; 3] = [
    "preprocess/src/transfuser/mod.rs",
    "collector/examples/",
    "preprocess/examples/",
];

/// What each crate may import of ours (ARCHITECTURE.md, "Crates and what each may import").
const LAYERS: [(&str, &[&str]); 6] = [
    ("publish", &[]),
    ("schemas", &[]),
    ("sim", &["schemas"]),
    ("traffic", &["sim", "schemas", "publish"]),
    ("collector", &["sim", "traffic", "schemas", "publish"]),
    ("preprocess", &["schemas", "publish"]),
];

/// The code of a file without its comments and without its inline test module.
fn code_of(text: &str) -> String {
    let before_tests = text.split("#[cfg(test)]").next().unwrap_or("");
    before_tests
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            !(t.starts_with("//") || t.starts_with("///") || t.starts_with("//!"))
        })
        .map(|l| l.split(" // ").next().unwrap_or(l))
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_test_file(path: &str) -> bool {
    path.starts_with("tests/") || path.contains("/tests/") || path.starts_with("fuzz/")
}

fn unsafe_outside(files: &[Source]) -> Vec<String> {
    files
        .iter()
        .filter(|f| !UNSAFE_ALLOWED.contains(&f.path.as_str()))
        .filter(|f| {
            code_of(&f.text)
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .any(|word| word == "unsafe")
        })
        .map(|f| f.path.clone())
        .collect()
}

fn anyhow_outside(files: &[Source]) -> Vec<String> {
    files
        .iter()
        .filter(|f| !is_test_file(&f.path))
        .filter(|f| {
            !ANYHOW_ALLOWED
                .iter()
                .chain(&ANYHOW_ALLOWED_ALSO)
                .any(|a| f.path.starts_with(a))
        })
        .filter(|f| code_of(&f.text).contains("anyhow"))
        .map(|f| f.path.clone())
        .collect()
}

fn topic_literals_outside(files: &[Source]) -> Vec<String> {
    let names: Vec<String> = Topic::ALL
        .iter()
        .map(|t| format!("\"{}\"", t.as_str()))
        .collect();
    files
        .iter()
        .filter(|f| !f.path.starts_with("schemas/") && !is_test_file(&f.path))
        .filter_map(|f| {
            let code = code_of(&f.text);
            names
                .iter()
                .find(|n| code.contains(n.as_str()))
                .map(|n| format!("{}: {n}", f.path))
        })
        .collect()
}

fn imports_up(files: &[Source]) -> Vec<String> {
    let mut out = Vec::new();
    for f in files {
        let Some((krate, allowed)) = LAYERS
            .iter()
            .find(|(k, _)| f.path.starts_with(&format!("{k}/src/")))
        else {
            continue;
        };
        let code = code_of(&f.text);
        for (i, _) in code.match_indices("mvdata_") {
            let used: String = code[i + "mvdata_".len()..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let ours = LAYERS.iter().any(|(k, _)| *k == used);
            if ours && used != *krate && !allowed.contains(&used.as_str()) {
                out.push(format!("{}: mvdata_{used}", f.path));
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

fn missing_module_docs(files: &[Source]) -> Vec<String> {
    files
        .iter()
        .filter(|f| !f.text.trim_start().starts_with("//!"))
        .map(|f| f.path.clone())
        .collect()
}

/// Every Rust source of the workspace (the fuzz targets included), from git's index.
fn workspace_sources() -> Vec<Source> {
    let root = workspace_root();
    let listed = std::process::Command::new("git")
        .args([
            "ls-files",
            "--cached",
            "--others",
            "--exclude-standard",
            "*.rs",
        ])
        .current_dir(root)
        .output()
        .expect("git ls-files");
    assert!(listed.status.success());
    String::from_utf8_lossy(&listed.stdout)
        .lines()
        .filter(|p| Path::new(&root.join(p)).is_file())
        .map(|p| Source {
            path: p.to_owned(),
            text: std::fs::read_to_string(root.join(p)).unwrap(),
        })
        .collect()
}

#[test]
fn the_workspace_keeps_its_architectures_invariants() {
    let files = workspace_sources();
    assert!(files.len() > 100, "{} sources", files.len());
    assert_eq!(unsafe_outside(&files), Vec::<String>::new(), "unsafe");
    assert_eq!(anyhow_outside(&files), Vec::<String>::new(), "anyhow");
    assert_eq!(
        topic_literals_outside(&files),
        Vec::<String>::new(),
        "topic literals"
    );
    assert_eq!(imports_up(&files), Vec::<String>::new(), "imports");
    assert_eq!(
        missing_module_docs(&files),
        Vec::<String>::new(),
        "module docs"
    );
    // The document names every place the rules allow.
    let doc = std::fs::read_to_string(workspace_root().join("docs/ARCHITECTURE.md")).unwrap();
    let named: BTreeSet<&str> = UNSAFE_ALLOWED
        .iter()
        .chain(&ANYHOW_ALLOWED)
        .chain(&ANYHOW_ALLOWED_ALSO)
        .copied()
        .filter(|p| !doc.contains(p))
        .collect();
    assert_eq!(
        named,
        BTreeSet::new(),
        "allowed in the tests, not named in the doc"
    );
}

#[test]
fn each_rule_fails_on_a_planted_violation() {
    let doc = "//! A module.\n";
    let planted = [
        source(
            "sim/src/geometry.rs",
            &format!("{doc}fn f() {{ unsafe {{ g() }} }}\n"),
        ),
        source("sim/src/route.rs", &format!("{doc}use anyhow::Result;\n")),
        source(
            "collector/src/episode.rs",
            &format!("{doc}const T: &str = \"/ego/state\";\n"),
        ),
        source(
            "sim/src/scene.rs",
            &format!("{doc}use mvdata_traffic::Sumo;\n"),
        ),
        source("preprocess/src/labels.rs", "use std::io;\n"),
    ];
    assert_eq!(unsafe_outside(&planted), ["sim/src/geometry.rs"]);
    assert_eq!(anyhow_outside(&planted), ["sim/src/route.rs"]);
    assert_eq!(
        topic_literals_outside(&planted),
        ["collector/src/episode.rs: \"/ego/state\""]
    );
    assert_eq!(imports_up(&planted), ["sim/src/scene.rs: mvdata_traffic"]);
    assert_eq!(missing_module_docs(&planted), ["preprocess/src/labels.rs"]);
    // Where the rules allow them, the same lines pass.
    let allowed = [
        source(
            "collector/src/bin/mvcollect/main.rs",
            &format!("{doc}fn f() {{ unsafe {{ g() }} }}\nuse anyhow::Result;\n"),
        ),
        source(
            "schemas/src/topics.rs",
            &format!("{doc}const T: &str = \"/ego/state\";\n"),
        ),
        source(
            "collector/src/episode.rs",
            &format!(
                "{doc}use mvdata_traffic::Sumo;\n// unsafe in a comment\n#[cfg(test)]\nconst T: &str = \"/ego/state\";\n"
            ),
        ),
    ];
    assert!(unsafe_outside(&allowed).is_empty());
    assert!(anyhow_outside(&allowed).is_empty());
    assert!(topic_literals_outside(&allowed).is_empty());
    assert!(imports_up(&allowed).is_empty());
    assert!(missing_module_docs(&allowed).is_empty());
}
