#!/usr/bin/env bash
# README's set-up: the command line's release build, and a virtual environment (.venv) holding
# the Python module (`pip install ./python`) and what its tests need.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
python3 -m venv .venv
.venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
.venv/bin/pip install --quiet --disable-pip-version-check ./python
echo "set up: target/release/musclewrap, and .venv with the Python module (.venv/bin/python -c 'import musclewrap')"
