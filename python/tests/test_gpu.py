"""The GPU engine through Python (on the software adapter where there is no GPU)."""

import json

import numpy as np

import brittle
from conftest import SMALL, STUDY, gpu_or_skip


def test_gpu_run_equals_the_cli(cli, tmp_path):
    gpu_or_skip()
    cli("run", "--engine", "gpu", "--out", tmp_path / "cli", "--set", "lattice.nx=40", "--set", "lattice.ny=41",
        "--set", "impact.f_max=0.75", "--set", "run.steps=600",
        "--set", "microstructure.microcracks.fraction=0.03", "--set", "seed=7")
    run = brittle.run(SMALL, engine="gpu", out=tmp_path / "py")
    want = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert run.summary["engine"] == "gpu" and run.summary["adapter"] == want["adapter"]
    for k in ["n_broken", "n_broken_total", "first_break_step", "final_kinetic_j", "final_potential_j"]:
        assert run.summary[k] == want[k], k
    for f in ["timeseries.csv", "bonds.csv"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f


def test_gpu_simulation_in_pieces_equals_its_run():
    gpu_or_skip()
    run = brittle.run(SMALL, engine="gpu", frames=[600])
    sim = brittle.Simulation(SMALL, engine="gpu")
    assert sim.engine[0] == "gpu"
    for step in [0, 250, 600]:
        sim.advance(step - sim.step)
        i = int(np.searchsorted(run.timeseries["step"], step))
        assert sim.observe()["n_broken"] == run.timeseries["n_broken"][i]
    assert np.array_equal(sim.displacements, run.frames[600].displacements)
    assert np.array_equal(sim.break_step, run.bonds.break_step)


def test_gpu_study_equals_the_cli(cli, tmp_path):
    gpu_or_skip()
    path = tmp_path / "study.json"
    path.write_text(json.dumps(STUDY))
    cli("study", path, "--out", tmp_path / "cli", "--engine", "gpu")
    records = brittle.study(STUDY, tmp_path / "py", engine="gpu")
    assert {r["engine"] for r in records} == {"gpu"}
    for f in ["conditions.csv", "runs.jsonl"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f


def test_gpu_residual_strength_equals_the_cpu():
    """A pulse, a damped relaxation and a tension test of the damaged sample: the GPU
    engine's stress and breaks are the CPU engine's (to the bit on lavapipe)."""
    gpu_or_skip()
    cfg = {
        "lattice": {"nx": 30, "ny": 31},
        "stages": [
            {"steps": 300, "impact": {"f_max": 0.6, "width": 8}},
            {"steps": 100, "damping": 2e8},
            {"steps": 500, "tension": {"strain_rate": 2e5}},
        ],
    }
    g = brittle.run(cfg, engine="gpu")
    c = brittle.run(cfg, engine="cpu")
    assert g.summary["engine"] == "gpu" and c.summary["engine"] == "cpu"
    strength = c.summary["residual_strength_pa"]
    assert strength > 0
    if "llvmpipe" in g.summary["adapter"]:
        assert np.array_equal(g.timeseries["stress_pa"], c.timeseries["stress_pa"])
        assert np.array_equal(g.bonds.break_step, c.bonds.break_step)
        assert g.summary["residual_strength_pa"] == strength
    else:
        assert abs(g.summary["residual_strength_pa"] / strength - 1) < 0.02


def test_gpu_fcc_run_and_simulation_equal_the_cpu():
    """An fcc run on the GPU engine: the CPU's fused f32 run (to the bit on lavapipe),
    whole and stepped in pieces."""
    gpu_or_skip()
    from test_fcc import FCC

    g = brittle.run(FCC, engine="gpu", frames=[300])
    c = brittle.run(FCC, engine="cpu", frames=[300])
    assert (g.summary["engine"], c.summary["engine"]) == ("gpu", "cpu")
    assert g.summary["n_broken"] > 0
    sim = brittle.Simulation(FCC, engine="gpu")
    sim.advance(170)
    sim.advance(130)
    if "llvmpipe" in g.summary["adapter"]:
        for name, column in c.timeseries.items():
            assert np.array_equal(g.timeseries[name], column), name
        assert np.array_equal(g.bonds.break_step, c.bonds.break_step)
        assert np.array_equal(sim.displacements, c.frames[300].displacements)
        assert sim.observe()["kinetic_j"] == c.timeseries["kinetic_j"][-1]
    else:
        assert abs(g.summary["n_broken"] - c.summary["n_broken"]) <= 0.1 * c.summary["n_broken"]
