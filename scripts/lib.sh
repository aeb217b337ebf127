# What the project's scripts share; `source` it after `cd` to the checkout's root:
#
#   cd "$(dirname "${BASH_SOURCE[0]}")/.."
#   source scripts/lib.sh
#
# - `say TEXT`: a line on stderr, prefixed with the script's name;
# - `setup [--test | --torch]`: scripts/bootstrap.sh (idempotent), then SUMO_HOME exported
#   from the project venv (an existing SUMO_HOME is kept);
# - `build_mvcollect`: the release build of mvcollect (all a collection needs).

SCRIPT_NAME=$(basename "$0")

say() { printf '%s: %s\n' "$SCRIPT_NAME" "$*" >&2; }

setup() {
  scripts/bootstrap.sh "$@"
  SUMO_HOME="${SUMO_HOME:-$(scripts/sumo-home.sh)}"
  export SUMO_HOME
}

build_mvcollect() {
  cargo build --release --locked -p mvdata-collector --bin mvcollect >&2
}
