# mvdata's container image: mvcollect and mvprep on the PATH, SUMO (eclipse-sumo from PyPI, in
# the project's venv) inside, for clusters (docs/distributed.md, "Container image").
#
#   scripts/build-image.sh -t mvdata:latest          # buildah or podman; see its header
#
# Two stages. `build` builds the project as scripts/bootstrap.sh and run.sh do, in /opt/mvdata
# (libsumo is linked with an absolute rpath into the venv, so the runtime keeps that path);
# `runtime` holds only what the binaries need: the two binaries, the venv with SUMO, and the
# Debian libraries SUMO's wheel links against.
#
# BUILDER must have a Rust toolchain of rust-toolchain.toml's version (cargo, clippy) on the
# PATH; BASE is a plain Debian 12.
ARG BUILDER=docker.io/library/rust:1.95.0-slim-bookworm
ARG BASE=docker.io/library/debian:bookworm-slim

FROM ${BUILDER} AS build
# pip takes the system's certificate authorities (with any the base image adds), not its own.
ENV PIP_CERT=/etc/ssl/certs/ca-certificates.crt
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      build-essential ca-certificates python3 python3-venv \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/mvdata
COPY . .
# The set-up of a new machine (system packages, the venv with SUMO), then the release binaries;
# mvprep without the Rerun SDK (an inspection tool, not needed on cluster nodes).
RUN scripts/bootstrap.sh \
 && cargo build --release --locked -p mvdata-collector --bin mvcollect \
 && cargo build --release --locked -p mvdata-preprocess --bin mvprep \
 && mkdir -p /opt/mvdata/bin \
 && cp target/release/mvcollect target/release/mvprep /opt/mvdata/bin/ \
 && strip /opt/mvdata/bin/mvcollect /opt/mvdata/bin/mvprep \
 && rm -rf target /root/.cargo/registry

FROM ${BASE} AS runtime
# What SUMO's wheel links against (the list of scripts/bootstrap.sh), and Python for the venv's
# policy helpers (msgpack, numpy).
RUN apt-get update -qq \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      libatomic1 libgl1 libx11-6 libxext6 libxrender1 zlib1g libexpat1 libzstd1 procps python3 \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/mvdata/.venv /opt/mvdata/.venv
COPY --from=build /opt/mvdata/bin /usr/local/bin
COPY --from=build /opt/mvdata/python /opt/mvdata/python
ENV SUMO_HOME=/opt/mvdata/.venv/lib/python3.11/site-packages/sumo
WORKDIR /data
ENTRYPOINT []
CMD ["mvcollect", "--help"]
