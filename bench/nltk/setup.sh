#!/bin/sh
# Creates bench/nltk/.venv with NLTK (the paper's parser library) from PyPI.
set -e
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet nltk
.venv/bin/python -c "import nltk; print('nltk', nltk.__version__)"
