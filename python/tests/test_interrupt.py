"""Ctrl-C stops a long computation cleanly, and the GIL is released while it runs."""

import os
import signal
import threading
import time

import pytest

import brittle
from conftest import STUDY

# Long enough that it cannot finish before the interrupt (seconds on one core).
LONG = {"lattice": {"nx": 300, "ny": 301}, "run": {"steps": 20000}}


def interrupt_after(seconds):
    """Sends this process SIGINT (what Ctrl-C sends) from another thread."""
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


def test_ctrl_c_stops_a_run_and_writes_nothing(tmp_path):
    interrupt_after(0.5)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        brittle.run(LONG, out=tmp_path / "out")
    assert time.monotonic() - start < 10
    assert not (tmp_path / "out" / "summary.json").exists()
    assert not list((tmp_path / "out").glob("*.csv"))
    # The directory lock is released: the next run into it goes ahead.
    brittle.run({"lattice": {"nx": 20, "ny": 20}, "run": {"steps": 50}}, out=tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").exists()


def test_ctrl_c_stops_advance_where_it_is():
    sim = brittle.Simulation(LONG)
    interrupt_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        sim.advance(20000)
    stopped = sim.step
    assert 0 < stopped < 20000
    sim.advance(10)
    assert sim.step == stopped + 10


def test_interrupted_study_resumes_to_the_same_records(tmp_path):
    # 8 runs of a tenth of a second or more each on one thread; the interrupt comes a
    # third of the way through (a fixed delay let a faster engine finish first).
    slow = dict(STUDY, base={"run": {"steps": 3000}}, seeds=4)
    start = time.monotonic()
    whole = brittle.study(slow, tmp_path / "whole", threads=1)
    interrupt_after((time.monotonic() - start) / 3)
    with pytest.raises(KeyboardInterrupt):
        brittle.study(slow, tmp_path / "cut", threads=1)
    assert not (tmp_path / "cut" / "conditions.csv").exists()
    kept = (tmp_path / "cut" / "runs.jsonl").read_text().splitlines()
    assert len(kept) < len(whole)
    assert brittle.study(slow, tmp_path / "cut", threads=1) == whole


def test_the_gil_is_released_while_running():
    ticks = 0
    done = threading.Event()

    def work():
        brittle.run({"lattice": {"nx": 150, "ny": 151}, "run": {"steps": 20000}})
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # Held for the whole run (a second or more), the main thread would tick a few times.
    assert ticks > 100
