#!/usr/bin/env bash
# Every performance figure of mvdata, measured side by side in one run on this machine, printed
# as a table and written to docs/performance.md (`--smoke`: tiny sizes, written to the work
# directory instead; it checks that the command works).
#   scripts/bench.sh [--smoke] [--work DIR]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/bootstrap.sh
export SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
missing=()
command -v zstd >/dev/null || missing+=(zstd)
[ -x /usr/bin/time ] || missing+=(time)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >&2
fi
# The same features as scripts/run.sh, so both leave the same binaries in target/release.
cargo build --release --locked -p mvdata-collector -p mvdata-preprocess -p mvdata-traffic --features mvdata-preprocess/rerun --bins >&2
cargo build --release --locked -p mvdata-traffic --example bench_step >&2
cargo build --release --locked -p mvdata-collector --example bench_sensors >&2
cargo build --release --locked -p mvdata-preprocess --features rerun --example mcap_payloads >&2
exec .venv/bin/python scripts/bench/run.py "$@"
