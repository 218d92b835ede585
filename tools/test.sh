#!/usr/bin/env bash
# README's one test command: every test, Rust and Python.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --locked
if [ ! -x .venv/bin/python ]; then
  echo "tools/test.sh: no .venv here: run the set-up first (bash tools/setup.sh)" >&2
  exit 1
fi
# The module rebuilt from the code as it stands (a wheel from before a change would test old
# code) by the venv's own maturin; cargo rebuilds only what changed.
export PATH="$PWD/.venv/bin:$PATH"
.venv/bin/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation --force-reinstall ./python
.venv/bin/python -m pytest python/tests -q
