#!/usr/bin/env bash
# cmake as the `cmake` crate runs it for cargo's C builds (.cargo/config.toml sets CMAKE to this
# script), with one change: building libjpeg-turbo's `install` target (turbojpeg-sys, from the
# source it vendors) builds only the static TurboJPEG library our JPEG encoder links, and
# installs that library and its header where turbojpeg-sys looks for them. libjpeg-turbo's
# `install` target also builds its tools, test programs and a second static library from the
# same sources; on 2 cores that was 116 s of a 280 s first build. The library is compiled from
# the same sources with the same flags either way. Every other cmake call passes through.
set -euo pipefail
if [ "${1:-}" = "--build" ] && [ -n "${2:-}" ] \
  && grep -qx 'CMAKE_PROJECT_NAME:STATIC=libjpeg-turbo' "$2/CMakeCache.txt" 2>/dev/null; then
  dir=$2
  shift 2
  rest=()
  while [ $# -gt 0 ]; do
    if [ "$1" = "--target" ]; then
      [ "${2:-}" = "install" ] || exec cmake --build "$dir" --target "$2" "${@:3}" "${rest[@]}"
      shift 2
    else
      rest+=("$1")
      shift
    fi
  done
  cmake --build "$dir" --target turbojpeg-static "${rest[@]}"
  cache() { sed -n "s/^$1:[A-Z]*=//p" "$dir/CMakeCache.txt"; }
  prefix=$(cache CMAKE_INSTALL_PREFIX)
  source=$(cache CMAKE_HOME_DIRECTORY)
  install -D -m 644 "$dir/libturbojpeg.a" "$prefix/lib/libturbojpeg.a"
  install -D -m 644 "$source/src/turbojpeg.h" "$prefix/include/turbojpeg.h"
  exit 0
fi
exec cmake "$@"
