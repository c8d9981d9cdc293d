"""The CSV and JSON tables as pandas and json read them."""

import pandas as pd

N_PARTICLES = 10_100
N_BONDS = 29_899


def test_bonds_csv(run_dir, summary):
    bonds = pd.read_csv(run_dir / "bonds.csv")
    assert len(bonds) == N_BONDS == summary["n_bonds"]
    assert list(bonds.columns[:3]) == ["bond", "p", "q"]
    # p and q are 0-based particle indices.
    assert bonds["p"].min() == 0 and bonds["q"].max() == N_PARTICLES - 1
    # Bonds broken during the run have their step; pre-broken and intact ones are empty.
    broke = bonds["break_step"].notna() & (bonds["prebroken"] == 0)
    assert broke.sum() == summary["n_broken"] > 0


def test_timeseries_csv(run_dir, summary):
    ts = pd.read_csv(run_dir / "timeseries.csv")
    last = ts.iloc[-1]
    assert last["step"] == 5000
    assert last["n_broken"] == summary["n_broken"]
    assert last["n_broken_matrix"] + last["n_broken_gb"] == last["n_broken"]
    assert summary["n_particles"] == N_PARTICLES
