"""brittle.Simulation: stepping in pieces is the whole run."""

import numpy as np
import pytest

import brittle
from conftest import SMALL


def test_advance_in_pieces_equals_a_full_run():
    run = brittle.run(SMALL, frames=[600])
    sim = brittle.Simulation(SMALL)
    assert sim.step == 0 and sim.steps == 600 and sim.observe_every == 10
    ts = run.timeseries
    pieces = [3, 7, 10, 13, 7]  # uneven, to cross the observation steps
    for i, step in enumerate(ts["step"]):
        while sim.step < step:
            sim.advance(min(pieces[i % len(pieces)], step - sim.step))
        row = sim.observe()
        assert list(row) == list(ts)
        for name, values in ts.items():
            assert row[name] == values[i], (name, step)
    assert sim.step == 600
    last = run.frames[600]
    assert np.array_equal(sim.displacements, last.displacements)
    assert np.array_equal(sim.velocities, last.velocities)
    assert np.array_equal(sim.break_step, run.bonds.break_step)
    assert np.array_equal(sim.broken, run.bonds.break_step >= 0)
    assert np.array_equal(sim.positions, run.positions)


def test_run_to_end_and_beyond():
    sim = brittle.Simulation(SMALL, seed=7)
    sim.run_to_end()
    assert sim.step == sim.steps
    assert int(sim.broken.sum()) == brittle.run(SMALL).summary["n_broken_total"]
    sim.advance(50)  # past run.steps: the pulse is over, the waves go on
    assert sim.step == 650
    assert sim.engine[:2] == ("cpu", "f32")


def test_state_before_the_first_step():
    sim = brittle.Simulation(SMALL)
    n = len(sim.positions)
    assert sim.displacements.shape == (n, 2) and not sim.displacements.any()
    assert not sim.velocities.any()
    pre = sim.break_step
    assert set(np.unique(pre)) <= {-1, 0} and (pre == 0).any()
    o = sim.observe()
    assert o["step"] == 0 and o["n_broken"] == 0 and o["kinetic_j"] == 0.0


def test_bad_input():
    with pytest.raises(ValueError, match="`impact.f_max`"):
        brittle.Simulation({"impact": {"f_max": -0.5}})
    sim = brittle.Simulation(SMALL)
    with pytest.raises(ValueError, match="`n`"):
        sim.advance(-1)
