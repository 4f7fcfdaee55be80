#!/usr/bin/env bash
# The built wheel as a user installs it: a clean venv outside the checkout, the tested torch
# first, then the wheel (no extras) under the tested pins; from an empty folder, the installed
# package's checks (tools/release_smoke.py: site-packages, version, data, every env id),
# `semloco --version` and `semloco demo --quick`.
#
# Usage: tools/release_check.sh PYTHON DIST   (run from anywhere; DIST holds the built wheel)
set -euo pipefail
PYTHON=$1
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DIST=$(cd "$2" && pwd)
VENV=$ROOT/build/release-venv
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
# the checkout must not leak in: only the installed package is tested
unset PYTHONPATH
started=$(date +%s)

rm -rf "$VENV"
"$PYTHON" -m venv "$VENV"
PIP=("$VENV/bin/python" -m pip)
"${PIP[@]}" install --quiet --upgrade pip
# torch first, pinned: an unpinned torch would pull a multi-GB CUDA build
TORCH=$(grep -E "^torch==" "$ROOT/constraints.txt")
"${PIP[@]}" install --quiet "$TORCH"
grep -vE "^torch==" "$ROOT/constraints.txt" >"$WORK/pins.txt"
"${PIP[@]}" install --quiet "$DIST"/semloco-*.whl "$TORCH" -c "$WORK/pins.txt"
"${PIP[@]}" check
installed=$(date +%s)

cd "$WORK"
"$VENV/bin/python" "$ROOT/tools/release_smoke.py"
"$VENV/bin/semloco" --version
"$VENV/bin/semloco" demo --quick --out "$WORK/demo"
test -s "$WORK/demo/summary.json"
echo "release check: install $((installed - started)) s, checks $(($(date +%s) - installed)) s"
