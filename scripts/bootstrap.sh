#!/usr/bin/env bash
# Idempotent set-up of everything mvdata needs besides the Rust toolchain's own download: the
# pinned toolchain (rust-toolchain.toml) checked, the system libraries SUMO's wheel links
# against, the tools that build libjpeg-turbo and the zstd library (apt-get), and a
# project-local venv (.venv) with SUMO (eclipse-sumo from PyPI) and the policy helper's msgpack
# and numpy. `--test` also installs the Python readers the tests and the benchmark use
# (scripts/requirements.txt) and what `--torch` installs: Debian's CPU PyTorch, Pillow, msgpack
# and zstandard for the system Python (the torch policy example and the baselines run there).
# Seconds when already done.
#
#   scripts/bootstrap.sh [--test | --torch]
#
# Prints nothing on stdout; `source`-free: other scripts call it, then export SUMO_HOME with
# scripts/sumo-home.sh.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="$root/.venv"
requirements="$root/scripts/requirements-run.txt"
if [ "${1:-}" = "--test" ]; then requirements="$root/scripts/requirements.txt"; fi

log() { printf 'bootstrap: %s\n' "$*" >&2; }

# 0. The pinned Rust toolchain. rustup installs it from rust-toolchain.toml on first use where
#    it can reach its server; here we check it is there and say so clearly if it is not.
toolchain=$(sed -n 's/^channel = "\(.*\)"/\1/p' "$root/rust-toolchain.toml")
if ! (cd "$root" && cargo --version >/dev/null 2>&1 && cargo clippy --version >/dev/null 2>&1); then
  log "installing the Rust toolchain $toolchain (rust-toolchain.toml)"
  rustup toolchain install "$toolchain" --profile minimal --component clippy,rustfmt >&2
fi

# 1. System libraries of the eclipse-sumo wheel (no display needed), the tools that build
#    libjpeg-turbo from the source the turbojpeg-sys crate vendors (cmake, nasm for its SIMD),
#    and Debian's zstd library, which the zstd crates link (pkg-config finds it).
"$root/scripts/apt-install.sh" libgl1 libx11-6 libxext6 libxrender1 zlib1g libexpat1 procps cmake nasm \
  libzstd-dev pkg-config

# 2. The venv and its pinned packages (installed again only when the requirements change).
if [ ! -x "$venv/bin/python" ]; then
  log "creating $venv"
  python3 -m venv "$venv"
fi
stamp="$venv/.installed-$(basename "$requirements")"
if ! cat "$requirements" "$root/scripts/requirements-run.txt" | cmp -s - "$stamp"; then
  log "installing Python packages from scripts/$(basename "$requirements")"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements" >&2
  cat "$requirements" "$root/scripts/requirements-run.txt" > "$stamp"
fi

# 3. With `--test` or `--torch`: Debian's CPU PyTorch (1.13), Pillow, msgpack and zstandard for
#    the system Python 3.11, which python/examples/torch_policy.py and baselines/ run with
#    (PyPI's torch would pull about 3 GB of CUDA libraries; this installs in about a minute).
#    Debian's torch calls the system BLAS: OpenBLAS instead of the reference BLAS makes its
#    matrix products about ten times faster on the CPU.
if [ "${1:-}" = "--test" ] || [ "${1:-}" = "--torch" ]; then
  "$root/scripts/apt-install.sh" python3-torch python3-pil python3-msgpack python3-zstandard \
    libopenblas0-pthread
fi

# 4. With `--test`: Slurm and munge, for the test that runs the docs' job array on a real
#    single-node cluster (scripts/slurm-local.sh starts and stops it).
if [ "${1:-}" = "--test" ]; then
  "$root/scripts/apt-install.sh" slurm-wlm munge
fi
