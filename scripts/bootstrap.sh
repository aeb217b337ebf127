#!/usr/bin/env bash
# Idempotent set-up of everything mvdata needs besides the Rust toolchain's own download: the
# pinned toolchain (rust-toolchain.toml) checked, the system libraries SUMO's wheel links
# against, the tools that build libjpeg-turbo and the zstd library (apt-get), and a
# project-local venv (.venv) with SUMO (eclipse-sumo from PyPI) and the `mvdata` Python package
# (python/, installed editable). `--test` also installs the Python readers the tests and the
# benchmark use (scripts/requirements.txt) and what `--torch` installs: the torch venv
# (.venv-torch), Debian's CPU PyTorch with the `mvdata` package, where the torch policy example
# and the baselines run. Seconds when already done.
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
if ! cat "$requirements" "$root/scripts/requirements-run.txt" "$root/python/pyproject.toml" | cmp -s - "$stamp"; then
  log "installing Python packages from scripts/$(basename "$requirements") and the mvdata package (python/)"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$requirements" -e "$root/python" >&2
  cat "$requirements" "$root/scripts/requirements-run.txt" "$root/python/pyproject.toml" > "$stamp"
fi

# 3. With `--test` or `--torch`: the torch venv (.venv-torch), where python/examples/torch_policy.py
#    and baselines/ run: Debian's CPU PyTorch (1.13), Pillow, matplotlib, msgpack and zstandard
#    for the system Python 3.11, seen through --system-site-packages, and the `mvdata` package
#    with its `torch` and `jpeg` extras. PyPI's torch would pull about 3 GB of CUDA libraries
#    (this installs in about a minute). It is a venv of its own because Debian's torch is built
#    against NumPy 1.x, and the Rerun SDK in .venv needs NumPy 2. Debian's torch calls the system
#    BLAS: OpenBLAS instead of the reference BLAS makes its matrix products about ten times
#    faster on the CPU.
if [ "${1:-}" = "--test" ] || [ "${1:-}" = "--torch" ]; then
  "$root/scripts/apt-install.sh" python3-venv python3-torch python3-pil python3-matplotlib python3-msgpack \
    python3-zstandard libopenblas0-pthread
  torch_venv="$root/.venv-torch"
  if [ ! -x "$torch_venv/bin/python" ]; then
    log "creating $torch_venv"
    /usr/bin/python3 -m venv --system-site-packages "$torch_venv"
  fi
  torch_stamp="$torch_venv/.installed"
  if ! cat "$root/scripts/requirements-torch.txt" "$root/python/pyproject.toml" | cmp -s - "$torch_stamp"; then
    log "installing the mvdata package (python/) into $torch_venv"
    "$torch_venv/bin/python" -m pip install --quiet --disable-pip-version-check \
      -r "$root/scripts/requirements-torch.txt" -e "$root/python[torch,jpeg]" >&2
    # Debian's torch with the NumPy it was built for: a NumPy 2 pulled in by a package would break it.
    "$torch_venv/bin/python" -c 'import numpy, torch; torch.from_numpy(numpy.zeros(1))' \
      || { log "$torch_venv: torch cannot read NumPy $("$torch_venv/bin/python" -c 'import numpy; print(numpy.__version__)')"; exit 1; }
    cat "$root/scripts/requirements-torch.txt" "$root/python/pyproject.toml" > "$torch_stamp"
  fi
fi

# 4. With `--test`: Slurm and munge, for the test that runs the docs' job array on a real
#    single-node cluster (scripts/slurm-local.sh starts and stops it).
if [ "${1:-}" = "--test" ]; then
  "$root/scripts/apt-install.sh" slurm-wlm munge
fi
