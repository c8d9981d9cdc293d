#!/usr/bin/env bash
# brittle's exports read by the tools its users already have: LAMMPS, ASE, OVITO, meshio,
# VTK and pandas, from PyPI into a venv (target/interop-venv, made once). Needs python3 with venv
# and network for the first install; a machine without them still passes `cargo test`.
#
# Usage: tests/interop/run.sh [pytest args]
# BRITTLE_INTEROP_OVITO=0 skips installing OVITO (its tests then say SKIPPED, with why).
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$repo"
venv="${BRITTLE_INTEROP_VENV:-$repo/target/interop-venv}"
py="$venv/bin/python"
# The LAMMPS wheel loads libmpi from the mpich wheel, which installs it in the venv's lib.
export LD_LIBRARY_PATH="$venv/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
# The wheel's `lmp` executable, for the tests that run LAMMPS scripts.
export PATH="$venv/bin:$PATH"
if ! "$py" -c "import ase, meshio, vtk, pandas, pytest, lammps" 2>/dev/null; then
  echo "interop: making $venv from PyPI (tests/interop/requirements.txt)" >&2
  python3 -m venv "$venv"
  "$py" -m pip install --quiet --upgrade pip
  "$py" -m pip install --quiet -r tests/interop/requirements.txt
fi
if [ "${BRITTLE_INTEROP_OVITO:-1}" != 0 ] && ! "$py" -c "import ovito" 2>/dev/null; then
  echo "interop: installing OVITO's pip module (about 260 MB)" >&2
  if ! timeout 900 "$py" -m pip install --quiet ovito==3.17.2; then
    echo "interop: OVITO did not install; its tests will say SKIPPED" >&2
  fi
fi
cargo build --quiet --bin brittle
export BRITTLE_BIN="${BRITTLE_BIN:-$repo/target/debug/brittle}"
exec "$py" -m pytest -rs -q tests/interop "$@"
