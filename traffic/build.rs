//! Builds the C++ shim over libsumo and links `libsumocpp.so` from SUMO_HOME or the project venv.

use std::path::{Path, PathBuf};

const HINT: &str = "run scripts/bootstrap.sh (it installs eclipse-sumo==1.28.0 into .venv), \
                    or set SUMO_HOME to a SUMO install with include/libsumo and lib64/libsumocpp.so";

fn venv_sumo_home(workspace: &Path) -> Option<PathBuf> {
    let lib = workspace.join(".venv").join("lib");
    let mut candidates: Vec<PathBuf> = std::fs::read_dir(lib)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path().join("site-packages").join("sumo"))
        .filter(|p| p.is_dir())
        .collect();
    candidates.sort();
    candidates.pop()
}

fn main() {
    println!("cargo:rerun-if-env-changed=SUMO_HOME");
    println!("cargo:rerun-if-changed=cpp/shim.h");
    println!("cargo:rerun-if-changed=cpp/shim.cpp");
    println!("cargo:rerun-if-changed=src/ffi.rs");
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let workspace = manifest.parent().unwrap();
    let sumo_home = std::env::var_os("SUMO_HOME")
        .map(PathBuf::from)
        .filter(|p| p.join("include/libsumo/libsumo.h").is_file())
        .or_else(|| venv_sumo_home(workspace))
        .unwrap_or_else(|| panic!("SUMO with libsumo was not found; {HINT}"));
    let include = sumo_home.join("include");
    let lib_dir = sumo_home.join("lib64");
    if !include.join("libsumo/libsumo.h").is_file() || !lib_dir.join("libsumocpp.so").is_file() {
        panic!(
            "{} has no include/libsumo/libsumo.h or lib64/libsumocpp.so; {HINT}",
            sumo_home.display()
        );
    }
    cxx_build::bridge("src/ffi.rs")
        .file("cpp/shim.cpp")
        .include(&include)
        .std("c++17")
        .flag_if_supported("-Wno-unused-parameter")
        .compile("mvdata_sumo_shim");
    println!("cargo:rustc-link-search=native={}", lib_dir.display());
    println!("cargo:rustc-link-lib=dylib=sumocpp");
    // The rpath for this crate's own tests and examples; dependents add it from DEP_SUMOCPP_LIB_DIR.
    println!("cargo:rustc-link-arg=-Wl,-rpath,{}", lib_dir.display());
    println!("cargo:lib_dir={}", lib_dir.display());
    println!("cargo:rustc-env=MVDATA_SUMO_HOME={}", sumo_home.display());
}
