#!/usr/bin/env bash
# The Python API's tests: builds and installs the package (`pip install ./python`, the
# README's install command) into a venv (target/python-venv, made once from PyPI with
# python/tests/requirements.txt), then runs pytest on python/tests. The CLI binary the
# tests compare with is built here too (BRITTLE_BIN overrides it).
#
# Usage: python/tests/run.sh [pytest args]
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$repo"
venv="${BRITTLE_PYTHON_VENV:-$repo/target/python-venv}"
py="$venv/bin/python"
if ! "$py" -c "import maturin, pytest, numpy, pandas, matplotlib" 2>/dev/null; then
  echo "python: making $venv from PyPI (python/tests/requirements.txt)" >&2
  python3 -m venv "$venv"
  "$py" -m pip install --quiet --upgrade pip
  "$py" -m pip install --quiet -r python/tests/requirements.txt
fi
# Build isolation off: maturin comes from the venv (pinned above), not a fresh download;
# its build backend runs the `maturin` executable, so the venv's bin goes on PATH.
export PATH="$venv/bin:$PATH"
"$py" -m pip install --quiet --no-build-isolation --force-reinstall --no-deps ./python
cargo build --quiet --bin brittle
export BRITTLE_BIN="${BRITTLE_BIN:-$repo/target/debug/brittle}"
# Run from outside the source tree, so `import brittle` is the installed package.
cd "$repo/target"
exec "$py" -m pytest -rs -q "$repo/python/tests" "$@"
