#!/usr/bin/env bash
# Install what is missing, and nothing else: the system packages the stack needs (when
# root), a .venv on Python >= 3.11, and this package with its test extras (editable), every
# dependency at the version constraints.txt pins (the lock; ./scripts/lock.sh refreshes it).
# Safe to run again: each step is skipped when already done.
set -euo pipefail
cd "$(dirname "$0")/.."

# pybullet's EGL renderer (the Kinect's AFFORD_RENDERER=egl, and the ray caster's check in
# benchmarks/bench_kinect.py) needs libegl1 + Mesa's drivers; docker-compose (Debian's)
# checks compose.yaml offline in the tests; headless chromium loads the report in the
# tests (every image must decode); libjemalloc2 is the Kinect's and perception's allocator
# (services/allocator.py).
APT_PACKAGES=(libegl1 libgl1 libgl1-mesa-dri docker-compose chromium libjemalloc2)
missing=()
for pkg in "${APT_PACKAGES[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    echo "setup: installing system packages: ${missing[*]}"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    echo "setup: missing system packages: ${missing[*]} (run: sudo apt-get install ${missing[*]})" >&2
  fi
fi

python_ok() { "$1" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; }
PYTHON=${AFFORD_PYTHON:-}
if [ -z "$PYTHON" ]; then
  for candidate in python3.11 python3.12 python3.13 python3; do
    if command -v "$candidate" >/dev/null && python_ok "$candidate"; then PYTHON=$candidate; break; fi
  done
fi
[ -n "$PYTHON" ] || { echo "setup: Python >= 3.11 is needed (set AFFORD_PYTHON)" >&2; exit 1; }

if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv with $PYTHON"
  "$PYTHON" -m venv .venv
fi
stamp=.venv/.afford-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ] || [ constraints.txt -nt "$stamp" ]; then
  echo "setup: installing the package and its dependencies into .venv (pinned: constraints.txt)"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e '.[test]' -c constraints.txt
  touch "$stamp"
fi
