"""The package itself: stubs that match the extension, documentation, the example."""

import ast
import inspect
import os
import subprocess
import sys
from pathlib import Path

import pytest

import brittle
from brittle import _native
from conftest import REPO


def stub_names():
    tree = ast.parse(Path(brittle.__file__).with_name("_native.pyi").read_text())
    names = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names[node.name] = (
                {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
                if isinstance(node, ast.ClassDef)
                else None
            )
    return names


def test_stubs_name_what_the_extension_has():
    stubs = stub_names()
    public = {n for n in dir(_native) if not n.startswith("_")}
    assert set(stubs) == public
    for cls, methods in stubs.items():
        if methods is None:
            continue
        have = {n for n in dir(getattr(_native, cls)) if not n.startswith("_")}
        assert methods - {"__new__"} == have, cls


def test_every_public_name_is_documented():
    for name in brittle.__all__:
        obj = getattr(brittle, name)
        assert inspect.getdoc(obj), name
    for param in ["config", "engine", "frames", "seed", "ValueError", "KeyboardInterrupt"]:
        assert param in brittle.run.__doc__, param
    assert "shard" in brittle.study.__doc__


def test_the_example_runs(tmp_path):
    pytest.importorskip("matplotlib", reason="matplotlib is not installed (the example plots with it)")
    pytest.importorskip("pandas", reason="pandas is not installed (the example's study frame needs it)")
    script = REPO / "examples" / "python_quickstart.py"
    p = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True,
                       env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    assert "N_d = " in p.stdout
    for f in ["crack.png", "n_d_vs_time.png", "study/conditions.csv"]:
        assert (tmp_path / f).exists(), f
