#!/usr/bin/env bash
# The test command: set-up, formatting, lints, the API docs and the fuzz targets built, and
# every test of the workspace with every feature (the Rerun SDK included).
#
# Clippy runs inside the test build: clippy-driver compiles the workspace's own crates (it is
# rustc plus the lints) while the dependencies are built once, for the tests, instead of a
# second time in check mode. The lints are those of `cargo clippy --workspace --all-targets
# --all-features -- -D warnings`: every feature, warnings are errors, and every target the
# workspace has (libraries and their unit tests, binaries, integration tests, examples; it has
# no benches).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh
started=$SECONDS
setup --test
# A clean clone's build writes many GB (target/ and fuzz/target/): a full disk fails it midway
# (rustc: "No space left on device"), so the log says what there was.
say "   $(df -Ph . | awk 'NR == 2 { print $4 }') free on the build disk"

say "== cargo fmt --check"
cargo fmt --all -- --check

# How `cargo clippy` itself runs clippy: clippy-driver as the workspace's compiler, its
# arguments in CLIPPY_ARGS. Exported, so the builds the tests start (tests/src/lib.rs) match.
RUSTC_WORKSPACE_WRAPPER="$(rustup which clippy-driver)"
CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
export RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS
say "== cargo clippy -D warnings and the test build (all targets, all features)"
cargo test --workspace --all-features --locked --no-run
# Builds nothing (the test build made these binaries); it writes cargo's dep-info beside
# them, which the tests read to refuse a stale binary (tests/src/lib.rs).
cargo build --workspace --bins --all-features --locked
say "   built after $((SECONDS - started)) s"
say "== cargo doc -D warnings (the workspace's own crates)"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --all-features --locked
say "== the fuzz targets build (fuzz/, its own workspace; cargo fuzz runs them)"
cargo build --manifest-path fuzz/Cargo.toml --locked
say "== cargo test"
cargo test --workspace --all-features --locked "$@"
say "done in $((SECONDS - started)) s"
