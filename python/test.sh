#!/usr/bin/env bash
# The Python package's tests (issue 19): a virtual environment under target/ with the pinned test
# requirements, the package built and installed from this repository as a user would
# (`pip install ./python`, maturin), then pytest. The CLI the tests compare against is the one
# `cargo test` builds (target/debug/sensorless), unless SENSORLESS_BIN names another.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check -r python/requirements-test.txt
"$venv/bin/pip" install -q --disable-pip-version-check ./python
"$venv/bin/python" -m pytest -q python/tests
