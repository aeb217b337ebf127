#!/usr/bin/env bash
# The main job: set-up, a release build of mvcollect and mvprep, then `mvcollect` with the given arguments
# (default: the quick catalogue run `--vehicle-set catalogue`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/bootstrap.sh
export SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
if [ $# -eq 0 ]; then set -- --vehicle-set catalogue; fi
# mvprep too, with the Rerun export (its first build takes about 10 minutes), so the
# episodes can be turned into shards and inspected right away.
cargo build --release --locked -p mvdata-collector -p mvdata-preprocess --features mvdata-preprocess/rerun --bins >&2
exec target/release/mvcollect "$@"
