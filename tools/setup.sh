#!/usr/bin/env bash
# README's set-up: the command line's release build, and a virtual environment (.venv) holding
# the Python module (`pip install ./python`) and what its tests need.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
if ! python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
  echo "tools/setup.sh: the tests' pinned packages (python/requirements-test.txt) need Python 3.11 or newer; python3 is $(python3 --version 2>&1)" >&2
  exit 1
fi
python3 -m venv .venv
.venv/bin/pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
# Built by the pinned maturin just installed (no isolated build fetching another).
PATH="$PWD/.venv/bin:$PATH" .venv/bin/pip install --quiet --disable-pip-version-check --no-build-isolation ./python
echo "set up: target/release/musclewrap, and .venv with the Python module (.venv/bin/python -c 'import musclewrap')"
