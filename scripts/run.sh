#!/usr/bin/env bash
# The main job: set-up, a release build, then `mvcollect` with the given arguments
# (default: the quick catalogue run `--vehicle-set catalogue`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/bootstrap.sh
export SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
if [ $# -eq 0 ]; then set -- --vehicle-set catalogue; fi
cargo build --release --locked -p mvdata-collector --bin mvcollect >&2
exec target/release/mvcollect "$@"
