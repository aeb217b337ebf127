#!/usr/bin/env bash
# Installs the Debian packages named that are not installed yet (apt-get; sudo when not root).
# Seconds, and no apt-get call, when all are there. Used by bootstrap.sh, bench.sh and
# check-carla-garage.sh.
#
#   scripts/apt-install.sh PACKAGE...
set -euo pipefail
missing=()
for pkg in "$@"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
printf 'apt-install: installing %s\n' "${missing[*]}" >&2
$SUDO apt-get update -qq >&2
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
