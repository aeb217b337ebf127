#!/usr/bin/env bash
# Regenerates the sensor frames shown in docs/sensors.md (docs/img/frame-*.png): the MKZ 30 s
# into route 0 of each town kind (the default grid, a spider web, a random net) and of a real
# city imported from OpenStreetMap (SUMO's own Braunschweig scenario, tools/game/bs3d).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh
setup
build_mvcollect
tmp=$(mktemp -d)
render() {
  local name=$1
  shift
  target/release/mvcollect render --vehicle vehicle.lincoln.mkz_2017 --after-s 30 --seed 0 \
    --town-cache "$tmp/towns" --out "$tmp/$name" "$@" >/dev/null
  for f in rgb semantic; do cp "$tmp/$name/$f.png" "docs/img/frame-$name-$f.png"; done
}
render grid
for f in depth bev; do cp "$tmp/grid/$f.png" "docs/img/frame-$f.png"; done
render spider --town spider
render random --town random
render osm --net "$SUMO_HOME/tools/game/bs3d/bs.net.xml"
rm -r "$tmp"
echo "docs/img/frame-{grid,spider,random,osm}-{rgb,semantic}.png, docs/img/frame-{depth,bev}.png"
