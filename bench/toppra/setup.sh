#!/usr/bin/env bash
# Creates bench/toppra/.venv with toppra (PyPI) for the side-by-side time-scaling benchmark.
set -euo pipefail
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet --upgrade pip
.venv/bin/pip install --quiet toppra numpy
.venv/bin/python -c "import importlib.metadata as m, toppra; print('toppra', m.version('toppra'))"
