#!/bin/sh
# Creates bench/cpsat/.venv with OR-tools (CP-SAT). The Rust test suite never needs it.
set -e
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet ortools
echo "ready: bench/cpsat/.venv/bin/python bench/cpsat/staams_cpsat.py DIR SECONDS"
