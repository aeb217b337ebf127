#!/usr/bin/env bash
# Builds the container image of Containerfile with buildah (chroot isolation: no daemon, no
# OCI runtime needed) or, if there is no buildah, podman; with neither, it installs Debian's
# buildah.
#
#   scripts/build-image.sh [-t TAG] [--local-bases] [--push REGISTRY/NAME:TAG]
#
# The Containerfile's base images come from Docker Hub (rust:1.95.0-slim-bookworm to build,
# debian:bookworm-slim to run). `--local-bases` makes both here instead, for machines that
# reach only package registries: a Debian 12 root file system from debootstrap
# (localhost/mvdata-base:bookworm) and the same with this machine's pinned Rust toolchain
# copied in (localhost/mvdata-builder:1.95.0), with the certificate authorities this machine
# adds in /usr/local/share/ca-certificates. `--push` pushes the built image (log in first:
# `buildah login REGISTRY`). With buildah, the image is then checked by running a short
# collection and its shards inside it (MVDATA_IMAGE_CHECK=0 skips that). Prints the image id.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source scripts/lib.sh
tag=mvdata:latest local_bases=0 push=""
while [ $# -gt 0 ]; do
  case "$1" in
    -t) tag=$2; shift 2 ;;
    --local-bases) local_bases=1; shift ;;
    --push) push=$2; shift 2 ;;
    *) echo "usage: build-image.sh [-t TAG] [--local-bases] [--push DEST]" >&2; exit 2 ;;
  esac
done
if ! command -v buildah >/dev/null && ! command -v podman >/dev/null; then
  say "installing Debian's buildah (about 20 s)"
  scripts/apt-install.sh buildah
fi
if command -v buildah >/dev/null; then
  build=(buildah bud --isolation chroot --layers)
  tool=buildah
elif command -v podman >/dev/null; then
  build=(podman build)
  tool=podman
else
  say "neither buildah nor podman, and buildah could not be installed"; exit 1
fi
args=()
if [ "$local_bases" = 1 ]; then
  toolchain=$(sed -n 's/^channel = "\(.*\)"/\1/p' rust-toolchain.toml)
  if ! $tool images -q localhost/mvdata-base:bookworm | grep -q .; then
    say "making localhost/mvdata-base:bookworm with debootstrap (about 2 min)"
    scripts/apt-install.sh debootstrap
    rootfs=$(mktemp -d)
    debootstrap --variant=minbase bookworm "$rootfs" http://deb.debian.org/debian >&2
    rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
    ctr=$(buildah from scratch)
    buildah copy "$ctr" "$rootfs" / >/dev/null
    buildah commit --rm "$ctr" localhost/mvdata-base:bookworm >&2
    rm -rf "$rootfs"
  fi
  if ! $tool images -q "localhost/mvdata-builder:$toolchain" | grep -q .; then
    say "making localhost/mvdata-builder:$toolchain: the base with this machine's Rust $toolchain"
    rust=$(rustup which rustc --toolchain "$toolchain")
    rust=$(cd "$(dirname "$rust")/.." && pwd -P)
    ctr=$(buildah from localhost/mvdata-base:bookworm)
    for part in bin lib libexec etc; do
      [ -e "$rust/$part" ] && buildah copy "$ctr" "$rust/$part" "/usr/local/rust/$part" >/dev/null
    done
    # The certificate authorities this machine adds (a TLS-inspecting proxy's, say), so the
    # build reaches PyPI and crates.io as this machine does.
    if compgen -G "/usr/local/share/ca-certificates/*.crt" >/dev/null; then
      buildah copy "$ctr" /usr/local/share/ca-certificates/ /usr/local/share/ca-certificates/ >/dev/null
    fi
    buildah config --env PATH=/usr/local/rust/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$ctr"
    buildah commit --rm "$ctr" "localhost/mvdata-builder:$toolchain" >&2
  fi
  args+=(--build-arg "BUILDER=localhost/mvdata-builder:$toolchain" --build-arg "BASE=localhost/mvdata-base:bookworm")
fi
say "building $tag with $tool"
"${build[@]}" "${args[@]}" -f Containerfile -t "$tag" . >&2
# The image must work, not only build: a short collection of two vehicles and its shards, run
# in the image (buildah's chroot isolation needs no OCI runtime).
if [ "$tool" = buildah ] && [ "${MVDATA_IMAGE_CHECK:-1}" = 1 ]; then
  say "checking $tag: a 2-episode collection and its shards inside the image"
  ctr=$(buildah from "$tag")
  trap 'buildah rm "$ctr" >/dev/null 2>&1 || true' EXIT
  buildah run --isolation chroot "$ctr" -- sh -c '
    set -e
    mvcollect vehicles --vehicle-set holdout >/dev/null
    mvcollect --vehicle-set ids:vehicle.lincoln.mkz_2017,vehicle.carlamotors.firetruck \
      --routes 1 --route-length-m 100 --traffic 20 --jobs 2 --out /tmp/check >/dev/null
    mvprep shards /tmp/check -o /tmp/check-shards >/dev/null
    test "$(ls /tmp/check/episodes/*.mcap | wc -l)" = 2
    test -s /tmp/check-shards/index.json' >&2
  say "$tag works: 2 episodes recorded and made into shards inside it"
fi
if [ -n "$push" ]; then
  say "pushing $tag to $push"
  $tool push "$tag" "$push" >&2
fi
$tool images -q "$tag" | head -1
