#!/usr/bin/env bash
# Python tests of Ballast: builds the `ballast` package (crates/ballast-py, PEP 517 with maturin as
# the backend) into a virtual environment under target/, installs the peers the tests compare
# against (scipy, python-control, Pinocchio) from PyPI, and runs pytest on python/tests.
#
# Everything it creates stays under target/ (the venv, pip's cache). PYTHON picks the
# interpreter that makes the venv (default python3, >= 3.9).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/target/python-venv
export PIP_CACHE_DIR=$ROOT/target/pip-cache
export PIP_DISABLE_PIP_VERSION_CHECK=1
# headless plots in the examples
export MPLBACKEND=Agg
PY=${PYTHON:-python3}

# Versions the tests were written against (the reference data is Pinocchio 4.1 / scipy 1.17 /
# python-control 0.10); pinned loosely so that a fresh clone resolves the same majors.
DEPS=(
  "numpy>=1.24"
  "scipy>=1.11"
  "control>=0.10,<0.11"
  "pin>=3.0"
  "pytest>=7"
  "pandas>=2"
  "matplotlib>=3.7"
  "dask[distributed]>=2024.1"
)
STAMP=$VENV/.deps-$(printf '%s\n' "${DEPS[@]}" | cksum | cut -d' ' -f1)

if [ ! -x "$VENV/bin/python" ]; then
  echo "== python venv in $VENV ($($PY --version))"
  "$PY" -m venv "$VENV"
fi
if [ ! -e "$STAMP" ]; then
  echo "== pip install test dependencies"
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q "${DEPS[@]}"
  touch "$STAMP"
fi

echo "== pip install ./crates/ballast-py (maturin build, release)"
"$VENV/bin/python" -m pip install -q --force-reinstall --no-deps ./crates/ballast-py

echo "== pytest python/tests"
cd "$ROOT/python/tests"
"$VENV/bin/python" -m pytest -q -p no:cacheprovider "$@"
