#!/usr/bin/env bash
# Every performance figure of mvdata, measured side by side in one run on this machine, printed
# as a table and written to docs/performance.md (`--smoke`: tiny sizes, written to the work
# directory instead; it checks that the command works).
#   scripts/bench.sh [--smoke] [--work DIR]
# MVDATA_BENCH_PROFILE=dev builds and runs the tests' profile instead of release (the smoke
# test does, so the test command builds nothing twice); figures come from release only.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh
setup --test
scripts/apt-install.sh zstd time
profile="${MVDATA_BENCH_PROFILE:-release}"
export MVDATA_BENCH_PROFILE="$profile"
# The workspace with every feature, as scripts/test.sh builds it: the same dependency builds.
cargo build --profile "$profile" --locked --workspace --all-features --bins --examples >&2
exec .venv/bin/python scripts/bench/run.py "$@"
