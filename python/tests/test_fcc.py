"""One run on the FCC lattice from Python (lattice.kind = "fcc"): brittle.run equals
`brittle run` to the bit, and a Simulation stepped in pieces equals the whole run."""

import csv
import json

import numpy as np
import pytest

import brittle

# A 9 x 8 x 7 block (504 particles) with microcracks and a strong pulse: bonds break.
FCC = {
    "lattice": {"kind": "fcc", "nx": 9, "ny": 8, "nz": 7},
    "impact": {"f_max": 0.5, "radius": 3},
    "run": {"steps": 300, "observe_every": 50},
    "microstructure": {"microcracks": {"fraction": 0.03}},
    "seed": 5,
}

TIMINGS = {"wall_seconds", "particle_steps_per_second"}


def test_an_fcc_run_equals_the_cli(cli, tmp_path):
    config = tmp_path / "fcc.json"
    config.write_text(json.dumps(FCC))
    cli("run", "--config", config, "--out", tmp_path / "cli")
    run = brittle.run(FCC, out=tmp_path / "py", frames=[100, 300])
    want = json.loads((tmp_path / "cli" / "summary.json").read_text())
    got = {k: v for k, v in run.summary.items() if k not in TIMINGS}
    assert got == {k: v for k, v in want.items() if k not in TIMINGS}
    assert run.summary["lattice_kind"] == "fcc" and run.summary["n_broken"] > 0
    # The files it wrote are the CLI's, byte for byte.
    for f in ["timeseries.csv", "crack.png", "crack_sections.png"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    # The time series arrays are the CSV's values (written in their shortest exact form).
    with open(tmp_path / "cli" / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    ts = run.timeseries
    assert list(ts) == list(rows[0])
    assert ts["step"].dtype == np.int64 and ts["step"].tolist() == [int(r["step"]) for r in rows]
    for name in ["kinetic_j", "potential_j", "external_work_j"]:
        assert ts[name].tolist() == [float(r[name]) for r in rows], name
    n = 9 * 8 * 7
    assert run.positions.shape == (n, 3)
    b = run.bonds
    assert len(b) == want["n_bonds"]
    assert set(b.orientation) == {"0", "p60", "m60", "layer"}
    assert (b.break_step > 0).sum() == want["n_broken"]
    assert (b.break_step == 0).sum() == want["n_prebroken"] == b.prebroken.sum()
    assert list(run.frames) == [100, 300]
    last = run.frames[300]
    assert last.displacements.shape == last.velocities.shape == (n, 3)
    assert (last.break_step == b.break_step).all()
    assert run.crack_map()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_fcc_simulation_stepped_in_pieces_is_the_whole_run():
    run = brittle.run(FCC, frames=[300])
    sim = brittle.Simulation(FCC)
    assert (sim.steps, sim.observe_every, sim.step) == (300, 50, 0)
    assert sim.engine[0] == "cpu" and sim.positions.shape == (9 * 8 * 7, 3)
    rows = [sim.observe()]
    for n in [50, 30, 20, 25, 25, 50, 40, 10, 50]:
        sim.advance(n)
        if sim.step % 50 == 0:
            rows.append(sim.observe())
    assert sim.step == 300
    for name, column in run.timeseries.items():
        assert [r[name] for r in rows] == column.tolist(), name
    f = run.frames[300]
    assert np.array_equal(sim.displacements, f.displacements)
    assert np.array_equal(sim.velocities, f.velocities)
    assert np.array_equal(sim.break_step, f.break_step)
    assert sim.broken.sum() == (f.break_step >= 0).sum()


def test_a_bad_fcc_setting_is_named():
    with pytest.raises(ValueError, match="lattice.nz"):
        brittle.run({**FCC, "lattice": {"kind": "fcc", "nx": 9, "ny": 8, "nz": 0}})
    with pytest.raises(ValueError, match="frames"):
        brittle.run(FCC, frames=[301])
