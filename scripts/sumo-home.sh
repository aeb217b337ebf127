#!/usr/bin/env bash
# Prints SUMO_HOME of the project venv (run scripts/bootstrap.sh first).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
exec "$root/.venv/bin/python" -c 'import sumo; print(sumo.SUMO_HOME)'
