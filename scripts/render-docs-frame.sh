#!/usr/bin/env bash
# Regenerates the sensor frame shown in docs/sensors.md (docs/img/frame-*.png).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
scripts/bootstrap.sh
export SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
cargo build --release --locked -p mvdata-collector --bin mvcollect >&2
tmp=$(mktemp -d)
target/release/mvcollect render --vehicle vehicle.lincoln.mkz_2017 --after-s 30 --seed 0 --out "$tmp" >/dev/null
for f in rgb semantic depth bev; do cp "$tmp/$f.png" "docs/img/frame-$f.png"; done
rm -r "$tmp"
echo "docs/img/frame-{rgb,semantic,depth,bev}.png"
