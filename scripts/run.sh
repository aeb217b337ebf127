#!/usr/bin/env bash
# The main job: set-up, a release build of mvcollect (the collection needs nothing more), then
# `mvcollect` with the given arguments (default: the quick catalogue run `--vehicle-set
# catalogue`). After a collection, mvprep is built with the Rerun export (cargo feature
# `rerun`), so the episodes can be turned into shards and inspected next; its first build is
# long, which is why it comes after the data. MVDATA_SKIP_MVPREP=1 skips it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh
started=$SECONDS

say "set-up: system packages and SUMO into .venv (about 1 min the first time, then a second)"
setup
if [ $# -eq 0 ]; then set -- --vehicle-set catalogue; fi

if [ ! -x target/release/mvcollect ]; then
  say "building mvcollect (release; about 4 to 5 min the first time on 2 cores)"
fi
build_mvcollect
say "ready after $((SECONDS - started)) s; running: mvcollect $*"
status=0
target/release/mvcollect "$@" || status=$?

# A collection (no subcommand, or `run`) that recorded data: build mvprep for the next step.
case "$1" in -*|run) collection=1 ;; *) collection=0 ;; esac
if [ "$collection" = 1 ] && { [ "$status" = 0 ] || [ "$status" = 3 ]; } \
  && [ "${MVDATA_SKIP_MVPREP:-0}" != 1 ]; then
  if [ ! -x target/release/mvprep ]; then
    say "the data is on disk. Now building mvprep with the Rerun SDK (release; about 12 min" \
      "once on 2 cores; Ctrl-C skips it, the data is kept; MVDATA_SKIP_MVPREP=1 skips it next time)"
  fi
  cargo build --release --locked -p mvdata-preprocess --features rerun --bin mvprep >&2 \
    && say "mvprep is ready: target/release/mvprep shards data/ -o shards/ (see README)"
fi
exit "$status"
