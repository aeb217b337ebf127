#!/usr/bin/env bash
# The test command: set-up, formatting, lints, and every test of the workspace with every
# feature (the Rerun SDK included: its first build takes about 12 minutes).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/bootstrap.sh
export SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
echo "== cargo fmt --check" >&2
cargo fmt --all -- --check
echo "== cargo clippy" >&2
cargo clippy --workspace --all-targets --all-features --locked -- -D warnings
echo "== cargo test" >&2
cargo test --workspace --all-features --locked "$@"
