#!/usr/bin/env bash
# Refresh constraints.txt, the lock every set-up installs from (scripts/setup.sh, the Docker
# image): resolve pyproject.toml's dependencies and test extras afresh in a throw-away
# virtual environment, then pin every package it got. Run it, run the suite, commit both.
#   ./scripts/lock.sh        (about two minutes; needs the package registry)
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${AFFORD_PYTHON:-python3}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$PYTHON" -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install -q --upgrade pip
"$tmp/venv/bin/python" -m pip install -q -e '.[test]'
{
  echo "# The lock: every package the main job and the suite install, pinned."
  echo "# Refreshed by ./scripts/lock.sh on $(date -u +%Y-%m-%d) with $("$tmp/venv/bin/python" -V);"
  echo "# scripts/setup.sh installs with -c constraints.txt; tests/unit/test_style.py checks"
  echo "# that the installed versions are these."
  "$tmp/venv/bin/python" -m pip freeze --exclude-editable | grep -v '^pip=='
} > constraints.txt.tmp
mv constraints.txt.tmp constraints.txt
echo "lock: $(grep -vc '^#' constraints.txt) packages pinned in constraints.txt"
