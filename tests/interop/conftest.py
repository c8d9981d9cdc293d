"""Shared fixture of the interop tests: one run of the reference case with frames and
every export, written once per test session into a temporary folder."""

import json
import os
import subprocess
from pathlib import Path

import pytest

# Frames of the exported run: the start, the pulse's peak, and after it.
FRAMES = [0, 250, 500, 1000, 2500, 5000]
# Every export format `brittle run --export` offers: the particle trajectories and the
# LAMMPS files,
EXPORTS = ["xyz", "dump", "data"]

# and the VTK files.
EXPORTS += ["vtk"]


def brittle_bin():
    b = os.environ.get("BRITTLE_BIN")
    if not b or not Path(b).exists():
        pytest.exit("BRITTLE_BIN must name a built brittle binary (tests/interop/run.sh sets it)", 2)
    return b


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory):
    """The reference case run with frames and every export."""
    out = tmp_path_factory.mktemp("reference")
    cmd = [
        brittle_bin(), "run", "--out", str(out),
        "--frames", ",".join(map(str, FRAMES)),
        "--export", ",".join(EXPORTS),
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out


@pytest.fixture(scope="session")
def summary(run_dir):
    return json.loads((run_dir / "summary.json").read_text())
