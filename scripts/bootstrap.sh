#!/usr/bin/env bash
# Idempotent set-up of everything mvdata needs besides Rust: the system libraries SUMO's wheel
# links against (apt-get), and a project-local venv (.venv) with SUMO (eclipse-sumo from PyPI)
# and the Python readers the tests use. Seconds when already done.
#
# Prints nothing on stdout; `source`-free: other scripts call it, then export SUMO_HOME with
# scripts/sumo-home.sh.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
requirements="$root/scripts/requirements.txt"
stamp="$venv/.installed-requirements.txt"

log() { printf 'bootstrap: %s\n' "$*" >&2; }

# 1. System libraries of the eclipse-sumo wheel (no display needed), and the tools that build
#    libjpeg-turbo from the source the turbojpeg-sys crate vendors (cmake, nasm for its SIMD).
system_packages=(libgl1 libx11-6 libxext6 libxrender1 zlib1g libexpat1 procps cmake nasm)
missing=()
for pkg in "${system_packages[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  log "installing system packages: ${missing[*]}"
  $SUDO apt-get update -qq >&2
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
fi

# 2. The venv and its pinned packages (reinstalled only when requirements.txt changes).
if [ ! -x "$venv/bin/python" ]; then
  log "creating $venv"
  python3 -m venv "$venv"
fi
if ! cmp -s "$requirements" "$stamp"; then
  log "installing Python packages from scripts/requirements.txt"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements" >&2
  cp "$requirements" "$stamp"
fi
