#!/usr/bin/env bash
# Build the afford image the way an offline lab would: no image registry, no TLS to the
# Python index from inside a container.
#   1. a Debian bookworm base made with debootstrap over plain HTTP, `docker import`ed as
#      afford-base:bookworm (skipped when that image exists; AFFORD_BASE_IMAGE picks another,
#      e.g. python:3.11-slim where a registry is reachable);
#   2. a wheelhouse built on the host (`pip wheel` of the package and every dependency, and
#      the build backend), which the image installs from with --no-index;
#   3. `docker build` with those, tagged afford:latest (what compose.yaml runs).
# Needs root (debootstrap), a running Docker engine and the host's Python 3.11 (.venv), so
# the wheels match the base's python3.11.
#   deploy/docker-build.sh            then: docker-compose up   (or: docker compose up)
set -euo pipefail
cd "$(dirname "$0")/.."
base=${AFFORD_BASE_IMAGE:-afford-base:bookworm}
mirror=${AFFORD_DEBIAN_MIRROR:-http://deb.debian.org/debian}
python=${AFFORD_PYTHON:-.venv/bin/python}

if ! docker image inspect "$base" >/dev/null 2>&1; then
  [ "$base" = afford-base:bookworm ] || { echo "no image $base" >&2; exit 1; }
  command -v debootstrap >/dev/null || { echo "debootstrap is needed (apt-get install debootstrap)" >&2; exit 1; }
  root=$(mktemp -d /tmp/afford-rootfs-XXXX)
  trap 'rm -rf "$root"' EXIT
  echo "docker-build: debootstrap bookworm from $mirror (a few minutes)"
  debootstrap --variant=minbase --include=python3,python3-venv,ca-certificates \
    bookworm "$root" "$mirror" >/tmp/afford-debootstrap.log
  rm -rf "$root"/var/cache/apt/archives/*.deb
  tar -C "$root" -c . | docker import \
    --change 'ENV PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin' \
    --change 'CMD ["/bin/bash"]' - "$base"
fi

echo "docker-build: wheelhouse (pip wheel; cached wheels are reused)"
mkdir -p wheelhouse
"$python" -m pip wheel -q -w wheelhouse -c constraints.txt . "setuptools>=68" wheel

echo "docker-build: docker build afford:latest from $base"
docker build --network host --build-arg BASE_IMAGE="$base" -t afford:latest .
