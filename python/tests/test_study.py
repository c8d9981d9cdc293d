"""brittle.study: the CLI's study, its files, records and resume."""

import json

import pytest

import brittle
from conftest import STUDY


def test_study_equals_the_cli(cli, tmp_path):
    path = tmp_path / "study.json"
    path.write_text(json.dumps(STUDY))
    cli("study", path, "--out", tmp_path / "cli", "--threads", 2)
    records = brittle.study(STUDY, tmp_path / "py", threads=2)
    for f in ["conditions.csv", "runs.jsonl", "mean_timeseries.csv"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes(), f
    lines = (tmp_path / "cli" / "runs.jsonl").read_text().splitlines()
    assert records == [json.loads(l) for l in lines]
    assert [r["run"] for r in records] == list(range(4))
    # Running again resumes: nothing is redone, the same records come back.
    before = (tmp_path / "py" / "runs.jsonl").stat().st_mtime_ns
    assert brittle.study(path, tmp_path / "py") == records
    assert (tmp_path / "py" / "conditions.csv").read_bytes() == (tmp_path / "cli" / "conditions.csv").read_bytes()
    assert before <= (tmp_path / "py" / "runs.jsonl").stat().st_mtime_ns


def test_shards_return_their_slice(tmp_path):
    whole = brittle.study(STUDY, tmp_path / "whole", threads=1)
    parts = [brittle.study(STUDY, tmp_path / f"s{k}", threads=1, shard=(k, 2)) for k in range(2)]
    assert [r["run"] for r in parts[0]] == [0, 2]
    assert sorted(parts[0] + parts[1], key=lambda r: r["run"]) == whole
    assert not (tmp_path / "s0" / "conditions.csv").exists()
    with pytest.raises(ValueError, match="`shard`"):
        brittle.study(STUDY, tmp_path / "bad", shard=(2, 2))


def test_bad_study_names_the_key(tmp_path):
    bad = dict(STUDY, grid={"impact.f_max": [0.5, -1.0]})
    with pytest.raises(ValueError, match="impact.f_max"):
        brittle.study(bad, tmp_path / "bad")
    assert not (tmp_path / "bad" / "runs.jsonl").exists()


def test_study_frame(tmp_path):
    pd = pytest.importorskip("pandas", reason="pandas is not installed (brittle.study_frame needs it)")
    df = brittle.study_frame(STUDY, tmp_path / "s", threads=2)
    assert isinstance(df, pd.DataFrame)
    assert len(df) == 4
    for col in ["run", "condition", "replica", "seed", "impact.f_max", "n_broken", "n_broken_total"]:
        assert col in df.columns
    assert "series" not in df.columns
    records = brittle.study(STUDY, tmp_path / "s")
    assert df["n_broken"].tolist() == [r["n_broken"] for r in records]
    assert df["seed"].tolist() == [int(r["seed"]) for r in records]
    means = df.groupby("impact.f_max")["n_broken"].mean()
    assert means[0.75] > means[0.5]


def test_an_fcc_study_runs_in_python(tmp_path):
    fcc = {
        "base": {
            "lattice": {"kind": "fcc", "nx": 8, "ny": 8, "nz": 6},
            "impact": {"f_max": 0.5, "radius": 3},
            "run": {"steps": 200, "observe_every": 50},
        },
        "grid": {"microstructure.microcracks.fraction": [0.0, 0.05]},
        "seeds": 1,
    }
    records = brittle.study(fcc, tmp_path / "fcc", threads=2)
    assert len(records) == 2 and all(r["n_broken"] > 0 for r in records)
    assert records[1]["n_prebroken"] > 0 and records[0]["n_prebroken"] == 0
    brittle.check(fcc["base"])
    with pytest.raises(ValueError, match="impact.radius"):
        brittle.check({**fcc["base"], "impact": {"radius": -1}})
