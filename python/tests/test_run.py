"""brittle.run: the CLI's keys, checks and results, as numpy arrays."""

import csv
import json

import numpy as np
import pytest

import brittle
from conftest import SMALL

# Summary keys that are timings, different in every run.
TIMINGS = {"wall_seconds", "particle_steps_per_second"}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def without_timings(summary):
    return {k: v for k, v in summary.items() if k not in TIMINGS}


def test_reference_run_equals_the_cli(cli, tmp_path):
    cli("run", "--out", tmp_path / "cli")
    run = brittle.run(out=tmp_path / "py")
    want = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert run.summary["n_broken"] == want["n_broken"] > 0
    assert run.summary["first_break_step"] == want["first_break_step"]
    assert without_timings(run.summary) == without_timings(want)
    # The files it wrote are the CLI's, byte for byte (crack map included).
    for f in ["timeseries.csv", "bonds.csv", "crack.png", "crack.svg"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    # The arrays are the CSV's values at full precision.
    rows = read_csv(tmp_path / "cli" / "timeseries.csv")
    ts = run.timeseries
    assert list(ts) == list(rows[0])
    assert len(ts["step"]) == len(rows)
    for name in ["step", "n_broken", "n_broken_gb", "n_broken_p60"]:
        assert ts[name].dtype == np.int64
        assert ts[name].tolist() == [int(r[name]) for r in rows]
    for name in ["kinetic_j", "potential_j", "external_work_j", "energy_balance_j"]:
        # Rounded as the CSV rounds (10 significant digits), they are the CSV's values.
        assert [float(f"{x:.9e}") for x in ts[name]] == [float(r[name]) for r in rows]
        assert any(float(f"{x:.9e}") != x for x in ts[name])
    bonds = read_csv(tmp_path / "cli" / "bonds.csv")
    b = run.bonds
    assert len(b) == run.summary["n_bonds"] == len(bonds)
    assert b.p.tolist() == [int(r["p"]) for r in bonds]
    assert b.orientation.tolist() == [r["orientation"] for r in bonds]
    assert b.bond_class.tolist() == [r["class"] for r in bonds]
    csv_steps = [int(r["break_step"]) if r["break_step"] else -1 for r in bonds]
    assert b.break_step.tolist() == csv_steps


def test_break_steps_count_broken_and_prebroken():
    run = brittle.run(SMALL)
    s, b = run.summary, run.bonds
    assert s["n_prebroken"] > 0 and s["n_broken"] > 0
    assert (b.break_step >= 0).sum() == s["n_broken"] + s["n_prebroken"] == s["n_broken_total"]
    assert (b.break_step == 0).sum() == s["n_prebroken"] == b.prebroken.sum()
    assert np.array_equal(b.break_step == 0, b.prebroken)
    assert (b.break_step > 0).sum() == s["n_broken"]
    assert b.break_step.min() >= -1 and b.break_step.max() <= s["config"]["run"]["steps"]
    assert b.break_step[b.break_step > 0].min() == s["first_break_step"]


def test_positions_and_frames():
    run = brittle.run(SMALL, frames=[600, 0, 300])
    pos = run.positions
    n = run.summary["n_particles"]
    assert pos.shape == (n, 2)
    r0 = run.summary["material"]["r0"]
    assert pos[1, 0] - pos[0, 0] == pytest.approx(r0)
    assert list(run.frames) == [0, 300, 600]
    f0, f1 = run.frames[0], run.frames[600]
    assert f0.displacements.shape == (n, 2) and not f0.displacements.any()
    assert np.abs(f1.velocities).max() > 0
    assert np.array_equal(f1.break_step, run.bonds.break_step)
    assert (run.frames[300].break_step > 0).sum() <= (f1.break_step > 0).sum()
    with pytest.raises(KeyError):
        run.frames[100]


def test_seed_overrides_the_config():
    a = brittle.run(SMALL, seed=7).bonds.prebroken
    b = brittle.run(SMALL, seed=8).bonds.prebroken
    assert np.array_equal(a, brittle.run(SMALL).bonds.prebroken)
    assert not np.array_equal(a, b)


def test_crack_map_bytes_and_file(tmp_path):
    run = brittle.run(SMALL)
    png = run.crack_map()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert run.crack_map(tmp_path / "map.png") is None
    assert (tmp_path / "map.png").read_bytes() == png
    assert (tmp_path / "map.svg").read_text().startswith("<svg")


@pytest.mark.parametrize(
    "config, key",
    [
        ({"impact": {"f_max": -1}}, "impact.f_max"),
        ({"impact": {"fmax": 0.5}}, "impact.fmax"),
        ({"lattice": {"nx": 1}}, "lattice.nx"),
        ({"run": {"steps": "many"}}, "run.steps"),
    ],
)
def test_bad_input_raises_value_error_naming_the_key(config, key):
    with pytest.raises(ValueError, match=f"`{key}`"):
        brittle.run(config)
    with pytest.raises(ValueError, match=f"`{key}`"):
        brittle.check(config)


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="`engine`"):
        brittle.run(SMALL, engine="tpu")
    with pytest.raises(ValueError, match="`frames`"):
        brittle.run(SMALL, frames=[601])
    with pytest.raises(ValueError, match="`seed`"):
        brittle.run(SMALL, seed="x")
    with pytest.raises(ValueError, match="`precision`"):
        brittle.run({"precision": "f64"}, engine="gpu")


def test_config_file_path(tmp_path):
    p = tmp_path / "c.json"
    p.write_text(json.dumps(SMALL))
    assert brittle.run(p).summary["n_broken"] == brittle.run(SMALL).summary["n_broken"]
    brittle.check(p)


def test_threads_give_the_same_run():
    one = brittle.run(SMALL, threads=1, frames=[600])
    two = brittle.run(SMALL, threads=2, frames=[600])
    assert (one.summary["threads"], two.summary["threads"]) == (1, 2)
    for name, values in one.timeseries.items():
        assert np.array_equal(values, two.timeseries[name]), name
    assert np.array_equal(one.bonds.break_step, two.bonds.break_step)
    assert np.array_equal(one.frames[600].displacements, two.frames[600].displacements)
    sim = brittle.Simulation(SMALL, threads=2)
    assert sim.threads == 2
    sim.run_to_end()
    assert np.array_equal(sim.break_step, one.bonds.break_step)
    with pytest.raises(ValueError, match="`threads`"):
        brittle.run(SMALL, threads=0)
