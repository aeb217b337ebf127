#!/usr/bin/env bash
# Runs carla_garage's own TransFuser++ loader (team_code/data.py and config.py, unmodified, with
# their default configuration) over an `mvprep export` directory: the check that their
# `train.py --root_dir EXPORT` reads our data. carla_garage is not part of this repository and
# cannot be fetched by it (the machines reach package registries only), so bring a checkout:
#
#   scripts/check-carla-garage.sh /path/to/carla_garage EXPORT_DIR [--samples N]
#
# Sets up what their loader imports: Debian's CPU torch and OpenCV, scikit-learn, ujson, tqdm
# for the system Python (apt-get), and in .venv-tfpp (with the system packages) the CARLA
# client module (config.py imports it for its weather presets), laspy with LAZ, and imgaug.
# Prints their loader's report as JSON (tests/python/run_carla_garage_loader.py).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
garage=${1:?usage: scripts/check-carla-garage.sh CARLA_GARAGE_DIR EXPORT_DIR [--samples N]}
export_dir=${2:?usage: scripts/check-carla-garage.sh CARLA_GARAGE_DIR EXPORT_DIR [--samples N]}
shift 2
source "$root/scripts/lib.sh"
[ -f "$garage/team_code/data.py" ] || { say "$garage/team_code/data.py: not a carla_garage checkout"; exit 1; }

# About 2 minutes the first time.
"$root/scripts/apt-install.sh" python3-venv python3-torch python3-opencv python3-sklearn \
  python3-ujson python3-tqdm python3-scipy python3-skimage python3-imageio python3-shapely python3-six
venv="$root/.venv-tfpp"
if [ ! -x "$venv/bin/python" ]; then
  say "creating $venv (the system Python, with its packages)"
  /usr/bin/python3 -m venv --system-site-packages "$venv"
fi
if ! "$venv/bin/python" -c "import carla, laspy, lazrs, imgaug" 2>/dev/null; then
  say "installing carla, laspy and imgaug into $venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
    carla==0.9.16 'laspy[lazrs]==2.7.0' >&2
  # imgaug's own pins would replace Debian's OpenCV with a PyPI wheel; what it imports is there.
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps imgaug==0.4.0 >&2
fi
# Their loader disables OpenCV's threads per sample and uses numpy on one thread.
OPENBLAS_NUM_THREADS=1 PYTHONPATH="$garage/team_code" exec "$venv/bin/python" "$root/tests/python/run_carla_garage_loader.py" \
  "$garage" "$export_dir" "$@"
