"""brittle: dynamic fracture of impact-loaded brittle solids, from Python.

The same library as the ``brittle`` command line: every config key, default and check,
the CPU and GPU engines, studies with resume and shards. Results arrive as numpy arrays
and equal the command line's bit for bit for the same config, engine and seed.

>>> import brittle
>>> run = brittle.run({"impact": {"f_max": 0.75}})
>>> run.summary["n_broken"], run.timeseries["n_broken"][-1]

Units are SI (m, s, J, N) unless a name says otherwise (``time_ns``). Particle and bond
indices are 0-based, as in ``bonds.csv``. A config with ``lattice.kind = "fcc"`` (MODEL.md
section 9) runs in 3D: its arrays are N x 3 and its time series has the columns of its
``timeseries.csv``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native

__version__: str = _native.__version__

__all__ = [
    "Bonds",
    "Frame",
    "Run",
    "Simulation",
    "adapters",
    "check",
    "run",
    "study",
    "study_frame",
]

Config = Union[None, Mapping, str, "os.PathLike[str]"]
"""A run config: ``None`` (the reference case), a dict with the CLI's keys (only those
that differ from the defaults), or the path of a JSON config file."""


def _config_json(config: Config, what: str = "config") -> Optional[str]:
    if config is None:
        return None
    if isinstance(config, Mapping):
        try:
            return json.dumps(config, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise ValueError(f"invalid setting `{what}`: not expressible as JSON: {e}") from None
    if isinstance(config, (str, os.PathLike)):
        with open(config, encoding="utf-8") as f:
            return f.read()
    raise TypeError(f"{what} must be None, a dict or a path, got {type(config).__name__}")


def _overrides(seed: Optional[int]) -> List[str]:
    if seed is None:
        return []
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"invalid setting `seed`: {seed!r}; allowed: an integer 0 to 2**64 - 1")
    return [f"seed={int(seed)}"]


def _threads(threads: Optional[int]) -> int:
    if threads is None:
        return 0
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not 1 <= threads <= 1024:
        raise ValueError(f"invalid setting `threads`: {threads!r}; allowed: 1 to 1024, or None to choose")
    return int(threads)


def _engine(engine: str) -> str:
    if not isinstance(engine, str):
        raise ValueError(f'invalid setting `engine`: {engine!r}; allowed: "cpu", "gpu" or "auto"')
    return engine


@dataclass(frozen=True)
class Bonds:
    """The bond table of a run: the columns of ``bonds.csv`` as numpy arrays, one entry per
    bond in ``bonds.csv`` order.

    ``break_step`` is the step at which the bond broke, 0 if it was pre-broken (a
    microcrack) and -1 if it never broke; so ``(break_step >= 0).sum()`` is
    ``n_broken + n_prebroken`` of the summary. ``orientation`` is ``"0"``, ``"p60"`` or
    ``"m60"`` (on fcc also ``"layer"``, a bond between layers); ``bond_class`` the class
    name (``"matrix"``, ``"gb"``, ...).
    """

    p: np.ndarray
    q: np.ndarray
    orientation: np.ndarray
    bond_class: np.ndarray
    prebroken: np.ndarray
    break_step: np.ndarray

    def as_dict(self) -> Dict[str, np.ndarray]:
        """The columns by name, e.g. for ``pandas.DataFrame(run.bonds.as_dict())``."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}

    def __len__(self) -> int:
        return len(self.p)


@dataclass(frozen=True)
class Frame:
    """The state of a run at one step: ``displacements`` (m) and ``velocities`` (m/s),
    N x 2 arrays (x, y) by particle (N x 3 on fcc), and ``break_step`` by bond, as in
    :class:`Bonds`."""

    step: int
    displacements: np.ndarray
    velocities: np.ndarray
    break_step: np.ndarray


class _Frames(Mapping):
    """The frames of a run by step (read-only mapping)."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self._steps = list(native.frame_steps())
        self._cache: Dict[int, Frame] = {}

    def __getitem__(self, step: int) -> Frame:
        if step not in self._cache:
            d = self._native.frame(int(step))
            self._cache[step] = Frame(step=int(step), **d)
        return self._cache[step]

    def __iter__(self) -> Iterator[int]:
        return iter(self._steps)

    def __len__(self) -> int:
        return len(self._steps)

    def __repr__(self) -> str:
        return f"<frames at steps {self._steps}>"


class Run:
    """A finished run, as :func:`run` returns it.

    Attributes
    ----------
    summary : dict
        The keys of ``summary.json`` (counts, first break, energies, timings, material and
        the fully resolved config).
    timeseries : dict of str to numpy.ndarray
        The columns of ``timeseries.csv`` (step, time_ns, n_broken, ..., energy_balance_j,
        then stage, strain and stress_pa where the run has them, and crack_tip_advance_um;
        on fcc: step, time_ns, n_broken, kinetic_j, potential_j, external_work_j),
        one value per observation (step 0, every ``run.observe_every`` steps, the last
        step), at full precision (the CSV rounds energies to 10 significant digits).
    bonds : Bonds
        The bond table with every bond's break step.
    positions : numpy.ndarray
        Reference sites (the undeformed lattice), N x 2 (N x 3 on fcc), m.
    frames : mapping of int to Frame
        The state at each step asked for with ``frames=``.
    """

    def __init__(self, native: Any) -> None:
        self._native = native
        self._summary: Optional[dict] = None
        self._timeseries: Optional[Dict[str, np.ndarray]] = None
        self._bonds: Optional[Bonds] = None
        self.frames: Mapping = _Frames(native)

    @property
    def summary(self) -> dict:
        if self._summary is None:
            self._summary = json.loads(self._native.summary_json())
        return self._summary

    @property
    def timeseries(self) -> Dict[str, np.ndarray]:
        if self._timeseries is None:
            self._timeseries = dict(self._native.timeseries())
        return self._timeseries

    @property
    def bonds(self) -> Bonds:
        if self._bonds is None:
            d = self._native.bonds()
            d["orientation"] = np.asarray(d["orientation"], dtype=str)
            d["bond_class"] = np.asarray(d["bond_class"], dtype=str)
            self._bonds = Bonds(**d)
        return self._bonds

    @property
    def positions(self) -> np.ndarray:
        return self._native.positions()

    def crack_map(self, path: Union[None, str, "os.PathLike[str]"] = None) -> Optional[bytes]:
        """The crack map ``brittle run`` draws as ``crack.png`` (on fcc: the broken bonds
        seen from the impact face, coloured by depth). With ``path``, writes the PNG there
        (and its SVG beside it, same name) and returns None; without, returns the PNG
        bytes (``IPython.display.Image(run.crack_map())`` shows it in a notebook)."""
        return self._native.crack_map(None if path is None else os.fspath(path))

    def _repr_png_(self) -> bytes:
        return self.crack_map()

    def __repr__(self) -> str:
        s = self.summary
        return (
            f"<brittle.Run {s['engine']} {s['precision']}: {s['n_particles']} particles, "
            f"N_d = {s['n_broken']}, first break at step {s['first_break_step']}>"
        )


def run(
    config: Config = None,
    *,
    engine: str = "cpu",
    frames: Optional[Sequence[int]] = None,
    seed: Optional[int] = None,
    adapter: Optional[str] = None,
    out: Union[None, str, "os.PathLike[str]"] = None,
    threads: Optional[int] = None,
) -> Run:
    """Runs one simulation to the end, as ``brittle run`` does.

    Parameters
    ----------
    config : None, dict or path
        The run config with exactly the CLI's keys and defaults (``None``: the reference
        case of MODEL.md). Bad input raises ``ValueError`` naming the key and the allowed
        range, e.g. ``invalid setting `impact.f_max`: ...``.
    engine : "cpu", "gpu" or "auto"
        As ``brittle run --engine``: the GPU engine is f32 only; ``auto`` takes a hardware
        GPU if there is one, else the CPU.
    frames : sequence of int, optional
        Steps at which to keep the full state (``Run.frames[step]``).
    seed : int, optional
        Overrides the config's ``seed`` (microcracks, grains, phases).
    adapter : str, optional
        GPU adapter: the first whose name contains this (see :func:`adapters`).
    out : path, optional
        Also write the files ``brittle run --out`` writes there (``summary.json`` last).
    threads : int, optional
        CPU threads for this run, as ``brittle run --threads`` (default: every core from
        100,000 particles on, else one); any number gives bitwise the same results.

    The run computes with the GIL released; Ctrl-C stops it at its next observation and
    raises ``KeyboardInterrupt``, with nothing half-written in ``out``.
    """
    native = _native.run(
        _config_json(config),
        _overrides(seed),
        _engine(engine),
        adapter,
        [int(f) for f in (frames or [])],
        None if out is None else os.fspath(out),
        _threads(threads),
    )
    return Run(native)


def check(config: Config = None, *, seed: Optional[int] = None) -> None:
    """Checks a config as ``brittle run --check`` does, without running anything; raises
    ``ValueError`` naming the key and the allowed range when something is wrong."""
    _native.check(_config_json(config), _overrides(seed))


class Simulation:
    """A run driven step by step: stop, look, plot and go on.

    >>> sim = brittle.Simulation({"impact": {"f_max": 0.75}})
    >>> sim.advance(300)
    >>> sim.observe()["n_broken"], sim.broken.sum()

    Stepping in pieces gives exactly the states and observations of one whole run of the
    same config on the same engine. ``advance`` releases the GIL; Ctrl-C stops it within
    milliseconds (``KeyboardInterrupt``), and ``step`` then says where it stopped.
    """

    def __init__(
        self,
        config: Config = None,
        *,
        engine: str = "cpu",
        seed: Optional[int] = None,
        adapter: Optional[str] = None,
        threads: Optional[int] = None,
    ) -> None:
        self._native = _native.Simulation(
            _config_json(config), _overrides(seed), _engine(engine), adapter, _threads(threads)
        )

    def advance(self, n: int) -> None:
        """Advances ``n`` steps (any number, also past ``steps``; the pulse is zero after
        its fall)."""
        self._native.advance(int(n))

    def run_to_end(self) -> None:
        """Advances to ``steps``, the run length of the config."""
        self._native.advance(max(0, self.steps - self.step))

    def observe(self) -> Dict[str, Union[int, float]]:
        """Counts and energies now: one row of ``timeseries.csv`` as a dict."""
        return dict(self._native.observe())

    @property
    def step(self) -> int:
        """Steps done so far."""
        return self._native.step

    @property
    def steps(self) -> int:
        """The run length the config asks for (``run.steps``)."""
        return self._native.steps

    @property
    def dt(self) -> float:
        """Time step, s."""
        return self._native.dt

    @property
    def observe_every(self) -> int:
        """Steps between observations of a whole run (``run.observe_every``)."""
        return self._native.observe_every

    @property
    def engine(self) -> Tuple[str, str, Optional[str]]:
        """(engine, precision, adapter), as in ``summary.json``."""
        return self._native.engine

    @property
    def threads(self) -> int:
        """CPU threads stepping it (``threads=``, or chosen by the sample's size)."""
        return self._native.threads

    @property
    def displacements(self) -> np.ndarray:
        """Displacements from the lattice sites now, N x 2 (N x 3 on fcc), m."""
        return self._native.displacements

    @property
    def velocities(self) -> np.ndarray:
        """Velocities now, N x 2 (N x 3 on fcc), m/s."""
        return self._native.velocities

    @property
    def break_step(self) -> np.ndarray:
        """Per bond: the step it broke, 0 if pre-broken, -1 if intact."""
        return self._native.break_step

    @property
    def broken(self) -> np.ndarray:
        """Per bond: whether it is broken now (pre-broken or broken during the run)."""
        return self._native.broken

    @property
    def positions(self) -> np.ndarray:
        """Reference sites, N x 2 (N x 3 on fcc), m."""
        return self._native.positions

    def __repr__(self) -> str:
        e, p, _ = self.engine
        return f"<brittle.Simulation {e} {p} at step {self.step} of {self.steps}>"


def study(
    study: Union[Mapping, str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    *,
    engine: str = "cpu",
    threads: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    adapter: Optional[str] = None,
    gpu_batch: int = 512,
) -> List[dict]:
    """Runs (or resumes) a study into ``out`` exactly as ``brittle study`` does, and returns
    its records: one dict per run (the lines of ``runs.jsonl``), sorted by run.

    Parameters
    ----------
    study : dict or path
        The study file's content (``base``, ``grid`` and/or ``conditions``, ``seeds``,
        ``seed``) or its path.
    out : path
        Output directory; calling again with it resumes, redoing no finished run.
    engine : "cpu", "gpu" or "auto"
        CPU threads over runs, or GPU replica batches (f32).
    threads : int, optional
        CPU worker threads (default: all cores).
    shard : (k, n), optional
        Run only slice k of n (0 <= k < n); the records returned are that slice's.
    adapter, gpu_batch
        As ``brittle study --adapter`` and ``--gpu-batch``.

    Ctrl-C stops it (``KeyboardInterrupt``): finished runs stay in ``runs.jsonl`` and the
    next call resumes.
    """
    records = _native.study(
        _config_json(study, "study"),
        os.fspath(out),
        _engine(engine),
        adapter,
        0 if threads is None else int(threads),
        None if shard is None else (int(shard[0]), int(shard[1])),
        int(gpu_batch),
    )
    return json.loads(records)


_run_study = study


def study_frame(
    study: Union[Mapping, str, "os.PathLike[str]"],
    out: Union[str, "os.PathLike[str]"],
    **kwargs: Any,
) -> "pandas.DataFrame":  # noqa: F821
    """:func:`study` as a pandas DataFrame: one row per run, the condition's settings as
    columns named by their dotted keys, then the counts (``n_broken``, ``n_broken_total``,
    ...). The per-run time series are left out (they are in :func:`study`'s records).
    Needs pandas (``pip install pandas``); brittle itself does not."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("brittle.study_frame needs pandas: pip install pandas") from None
    rows = []
    for r in _run_study(study, out, **kwargs):
        row = {"run": r["run"], "condition": r["condition"], "replica": r["replica"]}
        row["seed"] = int(r["seed"])
        row.update(r["params"])
        row.update({k: v for k, v in r.items() if k not in row and k not in ("params", "series")})
        rows.append(row)
    return pd.DataFrame(rows)


def adapters() -> List[dict]:
    """The GPU adapters wgpu finds (name, backend, device type, driver and the limits the
    GPU engine uses), as ``brittle info`` lists them."""
    return json.loads(_native.adapters())
