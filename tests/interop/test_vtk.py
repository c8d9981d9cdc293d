"""The VTK XML files (vtk/frame_STEP.vtu and vtk/run.pvd) as meshio, VTK's XML reader and
OVITO read them."""

import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

from conftest import FRAMES

N_PARTICLES = 10_100
N_BONDS = 29_899
POINT_ARRAYS = {
    "id": 1,
    "displacement_um": 3,
    "velocity_m_per_s": 3,
    "speed_m_per_s": 1,
    "broken_bonds": 1,
    "grain": 1,
}
CELL_ARRAYS = ["bond", "bond_class", "broken", "break_step"]
# The pulse has passed through the sample by these frames.
AFTER_PULSE = [s for s in FRAMES if s >= 250]


@pytest.fixture(scope="module")
def vtk_dir(run_dir):
    return run_dir / "vtk"


@pytest.fixture(scope="module")
def bonds(run_dir):
    return pd.read_csv(run_dir / "bonds.csv")


def broken_at(bonds, step):
    """Bonds broken at `step`: pre-broken ones and those with break_step <= step."""
    during = bonds["break_step"].notna() & (bonds["break_step"] <= step)
    return int((during | (bonds["prebroken"] == 1)).sum())


def dt_ns(summary):
    return summary["config"]["run"]["dt"] * 1e9


def test_pvd_lists_every_frame_with_its_time_in_ns(vtk_dir, summary):
    root = ET.parse(vtk_dir / "run.pvd").getroot()
    assert root.get("type") == "Collection"
    sets = root.find("Collection").findall("DataSet")
    assert [d.get("file") for d in sets] == [f"frame_{s:06d}.vtu" for s in FRAMES]
    times = [float(d.get("timestep")) for d in sets]
    assert times == pytest.approx([s * dt_ns(summary) for s in FRAMES], rel=1e-12)
    for d in sets:
        assert (vtk_dir / d.get("file")).exists()
    # No legacy files and no half-written ones.
    assert sorted(p.name for p in vtk_dir.iterdir()) == sorted(
        ["run.pvd"] + [d.get("file") for d in sets]
    )


def test_meshio_reads_every_frame(vtk_dir, bonds, summary):
    import meshio

    for step in FRAMES:
        m = meshio.read(vtk_dir / f"frame_{step:06d}.vtu")
        assert m.points.shape == (N_PARTICLES, 3)
        blocks = {c.type: c.data for c in m.cells}
        assert blocks["line"].shape == (N_BONDS, 2)
        assert blocks["vertex"].shape == (N_PARTICLES, 1)
        # Bond cells come first, in bonds.csv order.
        assert m.cells[0].type == "line"
        assert (blocks["line"][:, 0] == bonds["p"]).all()
        assert (blocks["line"][:, 1] == bonds["q"]).all()
        for name, comps in POINT_ARRAYS.items():
            a = m.point_data[name]
            assert a.shape[0] == N_PARTICLES, name
            assert (a.shape[1] if a.ndim > 1 else 1) == comps, name
        for name in CELL_ARRAYS:
            line, vertex = m.cell_data[name]
            assert len(line) == N_BONDS and len(vertex) == N_PARTICLES, name
        assert float(m.field_data["TimeValue"][0]) == pytest.approx(step * dt_ns(summary))
        assert int(m.field_data["step"][0]) == step
        broken = int(m.cell_data["broken"][0].sum())
        assert broken == broken_at(bonds, step), step
        assert int(m.point_data["broken_bonds"].sum()) == 2 * broken
        speed = m.point_data["speed_m_per_s"].reshape(-1)
        if step in AFTER_PULSE:
            assert np.abs(m.point_data["velocity_m_per_s"]).max() > 0, step
            assert speed.max() > 0
        v = m.point_data["velocity_m_per_s"]
        assert np.allclose(speed, np.hypot(v[:, 0], v[:, 1]), rtol=1e-5, atol=1e-9)
    # The last frame: every bond broken in the run, and the pre-broken ones.
    last = meshio.read(vtk_dir / f"frame_{FRAMES[-1]:06d}.vtu")
    steps = last.cell_data["break_step"][0]
    assert int(((steps > 0)).sum()) == summary["n_broken"] > 0
    assert int(last.cell_data["broken"][0].sum()) == summary["n_broken_total"]


def vtk_read(path):
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader
    from vtkmodules.util.numpy_support import vtk_to_numpy

    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    g = r.GetOutput()
    pd_, cd = g.GetPointData(), g.GetCellData()
    arrays = {}
    for data in (pd_, cd, g.GetFieldData()):
        for i in range(data.GetNumberOfArrays()):
            a = data.GetArray(i)
            arrays[a.GetName()] = vtk_to_numpy(a)
    return r, g, arrays


def test_vtk_xml_reader_shows_every_array_by_default(vtk_dir, bonds, summary):
    from vtkmodules.vtkCommonDataModel import VTK_LINE, VTK_VERTEX

    for step in FRAMES:
        r, g, a = vtk_read(vtk_dir / f"frame_{step:06d}.vtu")
        assert r.GetNumberOfPointArrays() == len(POINT_ARRAYS)
        assert r.GetNumberOfCellArrays() == len(CELL_ARRAYS)
        for i in range(r.GetNumberOfPointArrays()):
            assert r.GetPointArrayStatus(r.GetPointArrayName(i)) == 1
        assert g.GetNumberOfPoints() == N_PARTICLES
        assert g.GetNumberOfCells() == N_BONDS + N_PARTICLES
        types = np.array([g.GetCellType(c) for c in range(g.GetNumberOfCells())])
        assert (types[:N_BONDS] == VTK_LINE).all() and (types[N_BONDS:] == VTK_VERTEX).all()
        for name, comps in POINT_ARRAYS.items():
            assert g.GetPointData().GetArray(name).GetNumberOfTuples() == N_PARTICLES, name
            assert g.GetPointData().GetArray(name).GetNumberOfComponents() == comps, name
        for name in CELL_ARRAYS:
            assert g.GetCellData().GetArray(name).GetNumberOfTuples() == N_BONDS + N_PARTICLES
        assert a["TimeValue"][0] == pytest.approx(step * dt_ns(summary))
        assert int(a["broken"][:N_BONDS].sum()) == broken_at(bonds, step)
        assert (a["bond"][:N_BONDS] == np.arange(N_BONDS)).all()
        if step in AFTER_PULSE:
            assert a["speed_m_per_s"].max() > 0, step


def test_formats_agree_on_velocity(run_dir, vtk_dir):
    """The last frame's velocities equal those of the extended XYZ trajectory (m/s both)."""
    import meshio

    m = meshio.read(vtk_dir / f"frame_{FRAMES[-1]:06d}.vtu")
    lines = (run_dir / "trajectory.xyz").read_text().splitlines()
    n = int(lines[0])
    block = lines[-n:]
    header = lines[-n - 1]
    assert f"step={FRAMES[-1]}" in header
    props = header.split("Properties=")[1].split()[0].split(":")
    col, start = 0, None
    for i in range(0, len(props), 3):
        if props[i] in ("velo", "velocity"):
            start = col
        col += int(props[i + 2])
    assert start is not None, header
    xyz_v = np.array([[float(x) for x in l.split()[start : start + 2]] for l in block])
    assert np.allclose(m.point_data["velocity_m_per_s"][:, :2], xyz_v, rtol=1e-5, atol=1e-12)


def test_ovito_opens_the_collection(vtk_dir):
    ovito_io = pytest.importorskip("ovito.io", reason="OVITO's pip module is not installed")
    # OVITO 3.17 reads the .pvd's frame list but has no reader for .vtu (its VTP reader
    # takes vertex-only PolyData), so the frames hold no particles: OVITO users load
    # trajectory.xyz or trajectory.dump. Where a later OVITO loads them, they must count.
    pipeline = ovito_io.import_file(str(vtk_dir / "run.pvd"))
    assert pipeline.source.num_frames == len(FRAMES)
    data = pipeline.compute(len(FRAMES) - 1)
    assert data.attributes["SourceFile"].endswith(f"frame_{FRAMES[-1]:06d}.vtu")
    if data.particles is not None:
        assert data.particles.count == N_PARTICLES
