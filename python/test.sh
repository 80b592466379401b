#!/usr/bin/env bash
# The Python package's tests (issue 19): a virtual environment under target/ with the pinned test
# requirements, the package built and installed from this repository as a user would
# (`pip install ./python`, maturin; with the dev profile, below), then pytest. The CLI the tests
# compare against is the one `cargo test` builds (target/debug/sensorless), unless SENSORLESS_BIN
# names another.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=target/python-venv
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/pip" install -q --disable-pip-version-check -r python/requirements-test.txt
# The extension is built with the dev profile, not the package's own (`python` in pyproject.toml,
# what a user's `pip install ./python` gets): the dev profile has the settings and, after the
# README's `cargo test`, the compiled dependencies of the Rust suite, so only the extension's own
# crates are compiled here instead of every dependency once more.
MATURIN_PEP517_ARGS="--profile dev" "$venv/bin/pip" install -q --disable-pip-version-check ./python
"$venv/bin/python" -m pytest -q python/tests
