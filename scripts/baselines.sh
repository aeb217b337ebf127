#!/usr/bin/env bash
# The baselines study (docs/baselines.md): collect the wide sampled family and the test
# vehicles, make shards, train the privileged planners (physics-blind, concat, MVAdapt's
# attention, shuffled physics, a capability oracle, a pretrained capability encoder; several
# seeds) and the LiDAR family, measure them open loop, with counterfactual sweeps and closed
# loop, and write baselines/results.json, docs/baselines.md and its figures (docs/img/baselines/).
#
#   scripts/baselines.sh [--quick] [baselines/study.py options: --work, --steps, --device, ...]
#
# --quick runs the same pipeline at toy size in a few minutes and writes into
# baselines/work-quick/ (the committed report stays as it is). Set-up: bootstrap with
# `--torch` (.venv-torch: Debian's CPU PyTorch and the mvdata package), then release builds of mvcollect and
# mvprep (without the Rerun SDK: the study does not need it). MVDATA_BIN_DIR=DIR uses the
# mvcollect and mvprep in DIR instead of building (the test suite passes its own build).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
say() { printf 'baselines.sh: %s\n' "$*" >&2; }
started=$SECONDS

scripts/bootstrap.sh --torch
export SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
if [ -n "${MVDATA_BIN_DIR:-}" ]; then
  mvcollect=$MVDATA_BIN_DIR/mvcollect mvprep=$MVDATA_BIN_DIR/mvprep
else
  say "building mvcollect and mvprep (release; about 8 min the first time on 2 cores)"
  cargo build --release --locked -p mvdata-collector --bin mvcollect >&2
  # mvprep without the Rerun SDK, in a target directory of its own: the Rerun-enabled
  # target/release/mvprep that run.sh builds stays as it is.
  cargo build --release --locked -p mvdata-preprocess --bin mvprep --target-dir target/baselines >&2
  mvcollect=target/release/mvcollect mvprep=target/baselines/release/mvprep
fi
say "ready after $((SECONDS - started)) s"
# The torch venv (.venv-torch): Debian's python3-torch and the mvdata package.
# One OpenBLAS thread: torch's own threads share the cores (two thread pools on 2 cores made
# training steps three times as long and their times erratic).
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
.venv-torch/bin/python baselines/study.py --mvcollect "$mvcollect" --mvprep "$mvprep" "$@"
say "done in $((SECONDS - started)) s"
