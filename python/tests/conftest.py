"""Shared fixtures of the Python API's tests: the CLI binary the results are compared
with, and small configs that run in a fraction of a second."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# A small sample that breaks bonds within its run: microcracks (so some bonds are
# pre-broken) and a strong pulse, 600 steps.
SMALL = {
    "lattice": {"nx": 40, "ny": 41},
    "impact": {"f_max": 0.75},
    "run": {"steps": 600},
    "microstructure": {"microcracks": {"fraction": 0.03}},
    "seed": 7,
}

# A study of 2 conditions x 2 seeds on small samples.
STUDY = {
    "name": "python-test",
    "base": {"lattice": {"nx": 30, "ny": 30}, "run": {"steps": 400, "observe_every": 20}},
    "grid": {"impact.f_max": [0.5, 0.75]},
    "conditions": [{"microstructure.microcracks.fraction": 0.03}],
    "seeds": 2,
    "seed": 11,
}


@pytest.fixture(scope="session")
def cli():
    """Runs the brittle command line (BRITTLE_BIN, else target/debug/brittle, built if
    missing) and returns its completed process."""
    b = os.environ.get("BRITTLE_BIN") or str(REPO / "target" / "debug" / "brittle")
    if not Path(b).exists():
        subprocess.run(["cargo", "build", "--quiet", "--bin", "brittle"], cwd=REPO, check=True)

    def call(*args):
        p = subprocess.run([b, *map(str, args)], capture_output=True, text=True)
        assert p.returncode == 0, f"brittle {' '.join(map(str, args))} failed:\n{p.stderr}"
        return p

    return call


def gpu_or_skip():
    """Skips (fails in CI, where CI is set, as the Rust GPU tests do) without a GPU
    adapter."""
    import brittle

    if brittle.adapters():
        return
    why = "no GPU adapter (install mesa-vulkan-drivers for the software one, and set WGPU_BACKEND=vulkan)"
    if os.environ.get("CI"):
        pytest.fail(why)
    pytest.skip(why)
