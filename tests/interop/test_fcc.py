"""A 3D run on the FCC lattice (docs/3d.md) and its exports as ASE, meshio, VTK's XML
reader and OVITO read them: every particle in 3D, the bonds as lines, the frames in time,
the LAMMPS data files with their bonds."""

import json
import subprocess

import numpy as np
import pytest

from conftest import brittle_bin

NX, NY, NZ = 10, 10, 8
N = NX * NY * NZ
FRAMES = [0, 200, 400]


@pytest.fixture(scope="module")
def fcc_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("fcc")
    cmd = [
        brittle_bin(), "run", "--out", str(out),
        "--set", "lattice.kind=fcc", "--set", f"lattice.nx={NX}", "--set", f"lattice.ny={NY}",
        "--set", f"lattice.nz={NZ}", "--set", "impact.radius=3", "--set", "impact.f_max=0.6",
        "--set", "run.steps=400",
        "--frames", ",".join(map(str, FRAMES)), "--export", "xyz,dump,data,vtk",
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out


@pytest.fixture(scope="module")
def summary(fcc_dir):
    return json.loads((fcc_dir / "summary.json").read_text())


def test_ase_reads_every_frame_in_3d(fcc_dir, summary):
    import ase.io

    frames = ase.io.read(fcc_dir / "trajectory.xyz", index=":")
    assert [f.info["step"] for f in frames] == FRAMES
    layer = np.sqrt(2.0 / 3.0) * summary["material"]["r0"] * 1e6
    assert all(len(f) == N for f in frames)
    # At rest: NZ layers r0 sqrt(2/3) apart, from z = 0.
    z = np.unique(np.round(frames[0].positions[:, 2], 4))
    np.testing.assert_allclose(z, np.arange(NZ) * layer, atol=1e-4)
    # The pulse pushes layer 0 into the block (+z).
    assert frames[1].get_velocities()[:, 2].max() > 0.0


def test_meshio_and_vtk_read_points_bonds_and_vertices(fcc_dir, summary):
    import meshio
    import vtk

    m = meshio.read(fcc_dir / "vtk" / "frame_000400.vtu")
    assert m.points.shape == (N, 3)
    lines = m.cells_dict["line"]
    assert len(lines) == summary["n_bonds"] and len(m.cells_dict["vertex"]) == N
    # Every intact bond joins neighbours about r0 apart.
    broken = m.cell_data_dict["broken"]["line"].ravel()
    d = np.linalg.norm(m.points[lines[:, 0]] - m.points[lines[:, 1]], axis=1)
    r0_um = summary["material"]["r0"] * 1e6
    assert np.all(np.abs(d[broken == 0] / r0_um - 1.0) < 0.01)
    assert int(broken.sum()) == summary["n_broken"] + summary["n_prebroken"]
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(fcc_dir / "vtk" / "frame_000400.vtu"))
    r.Update()
    g = r.GetOutput()
    assert g.GetNumberOfPoints() == N and g.GetNumberOfCells() == N + summary["n_bonds"]


def test_the_crack_surface_reads_as_quads_on_the_broken_bonds(fcc_dir, summary):
    """vtk/cracks_STEP.vtu: one square per broken bond, in meshio and VTK's reader, at the
    bond's midpoint in the frame beside it; the collection lists every frame."""
    import meshio
    import vtk

    surface = meshio.read(fcc_dir / "vtk" / "cracks_000400.vtu")
    quads = surface.cells_dict["quad"]
    n = summary["n_broken"] + summary["n_prebroken"]
    assert len(quads) == n > 0 and surface.points.shape == (4 * n, 3)
    frame = meshio.read(fcc_dir / "vtk" / "frame_000400.vtu")
    lines = frame.cells_dict["line"]
    bonds = surface.cell_data_dict["bond"]["quad"].ravel()
    mids = 0.5 * (frame.points[lines[bonds, 0]] + frame.points[lines[bonds, 1]])
    centres = surface.points[quads].mean(axis=1)
    assert np.abs(centres - mids).max() < 1e-3  # um: both written to 1e-6
    steps = surface.cell_data_dict["break_step"]["quad"].ravel()
    assert (steps > 0).sum() == summary["n_broken"]
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(str(fcc_dir / "vtk" / "cracks_000400.vtu"))
    r.Update()
    assert r.GetOutput().GetNumberOfCells() == n
    pvd = (fcc_dir / "vtk" / "cracks.pvd").read_text()
    assert all(f"cracks_{s:06d}.vtu" in pvd for s in FRAMES)


def test_ovito_reads_xyz_dump_and_the_collection(fcc_dir):
    pytest.importorskip("ovito", reason="OVITO's pip module is not installed")
    import ovito.io

    for name in ["trajectory.xyz", "trajectory.dump"]:
        p = ovito.io.import_file(str(fcc_dir / name))
        assert p.source.num_frames == len(FRAMES), name
        data = p.compute(len(FRAMES) - 1)
        assert data.particles.count == N, name
        pos = data.particles["Position"][...]
        assert np.ptp(pos[:, 2]) > 1.0, name
    # OVITO 3.17 lists the .pvd's frames but has no .vtu reader (test_vtk.py says more).
    p = ovito.io.import_file(str(fcc_dir / "vtk" / "run.pvd"))
    assert p.source.num_frames == len(FRAMES)
    data = p.compute(len(FRAMES) - 1)
    if data.particles is not None:
        assert data.particles.count == N


def test_ase_and_ovito_read_the_data_file_in_3d(fcc_dir, summary):
    import re

    import ase.io

    path = fcc_dir / "data" / f"sample_{FRAMES[-1]:06d}.data"
    d = ase.io.read(path, format="lammps-data", atom_style="bond", units="micro", Z_of_type={1: 13})
    x = ase.io.read(fcc_dir / "trajectory.xyz", index=-1)
    assert len(d) == N
    # ASE converts micro units to its own: compare positions through the cell's scale.
    scale = np.diag(d.cell.array)[2] / np.diag(x.cell.array)[2]
    np.testing.assert_allclose(d.positions / scale, x.positions, atol=1e-5)
    assert np.ptp(d.positions[:, 2]) > 0.0
    types = [int(t) for s in d.arrays["bonds"] if s != "_" for t in re.findall(r"\((\d+)\)", s)]
    assert len(types) == summary["n_bonds"]
    assert types.count(2) == summary["n_broken"] + summary["n_prebroken"] and set(types) <= {1, 2}
    try:
        import ovito.io
    except ImportError:
        return
    data = ovito.io.import_file(str(path)).compute()
    assert data.particles.count == N and data.particles.bonds.count == summary["n_bonds"]
    assert [t.name for t in data.particles.bonds.bond_types.types] == ["matrix", "broken"]
    np.testing.assert_allclose(data.particles["Position"][...], x.positions, atol=1e-5)


def test_a_block_cut_by_a_pore_reads_with_its_particles_only(tmp_path):
    """geometry.holes on fcc: a spherical pore and a cylinder through the layers. The
    exports hold the present particles only (ids keep their site's number, with gaps)."""
    import ase.io
    import meshio

    holes = '[{"x": 5, "y": 4, "z": 3, "radius": 2.5}, {"x": 2, "y": 7, "radius": 1.6}]'
    cmd = [
        brittle_bin(), "run", "--out", str(tmp_path),
        "--set", "lattice.kind=fcc", "--set", f"lattice.nx={NX}", "--set", f"lattice.ny={NY}",
        "--set", f"lattice.nz={NZ}", "--set", "impact.radius=3", "--set", "impact.f_max=0.6",
        "--set", "run.steps=200", "--set", f"geometry.holes={holes}",
        "--frames", "0,200", "--export", "xyz,data,vtk",
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    s = json.loads((tmp_path / "summary.json").read_text())
    n = s["n_particles"]
    assert n < N
    frames = ase.io.read(tmp_path / "trajectory.xyz", index=":")
    assert [len(f) for f in frames] == [n, n]
    ids = frames[0].arrays["id"]
    assert len(set(ids)) == n and ids.max() <= N
    # No particle inside the pore (z in um from layer 0; r0 = 10 um).
    x = frames[0].positions
    r0 = s["material"]["r0"] * 1e6
    centre = np.array([5.0, 4.0, 3.0]) * r0
    assert np.linalg.norm(x - centre, axis=1).min() >= 2.5 * r0 * 0.999
    m = meshio.read(tmp_path / "vtk" / "frame_000200.vtu")
    assert m.points.shape == (n, 3)
    assert len(m.cells_dict["line"]) == s["n_bonds"] and m.cells_dict["line"].max() == n - 1
    d = ase.io.read(tmp_path / "data" / "sample_000200.data", format="lammps-data",
                    atom_style="bond", units="micro", Z_of_type={1: 13})
    assert len(d) == n
    try:
        import ovito.io
    except ImportError:
        return
    data = ovito.io.import_file(str(tmp_path / "data" / "sample_000200.data")).compute()
    assert data.particles.count == n and data.particles.bonds.count == s["n_bonds"]


def test_a_periodic_block_reads_as_periodic_along_x(tmp_path):
    """boundaries.left = right = periodic on fcc: ASE sees pbc along x with the period as
    the cell's x side; OVITO reads the data file's bonds across the seam at about r0."""
    import ase.io

    cmd = [
        brittle_bin(), "run", "--out", str(tmp_path),
        "--set", "lattice.kind=fcc", "--set", f"lattice.nx={NX}", "--set", f"lattice.ny={NY}",
        "--set", f"lattice.nz={NZ}", "--set", "impact.radius=3", "--set", "impact.f_max=0.3",
        "--set", "run.steps=200", "--set", "boundaries.left=periodic",
        "--set", "boundaries.right=periodic", "--frames", "0,200", "--export", "xyz,data",
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    s = json.loads((tmp_path / "summary.json").read_text())
    r0 = s["material"]["r0"] * 1e6
    frames = ase.io.read(tmp_path / "trajectory.xyz", index=":")
    assert list(frames[0].pbc) == [True, False, False]
    np.testing.assert_allclose(frames[0].cell.array[0, 0], NX * r0)
    # With the nearest image along x, every site's nearest neighbour is r0 away.
    d = frames[0].get_all_distances(mic=True)
    np.fill_diagonal(d, np.inf)
    np.testing.assert_allclose(d.min(axis=1), r0, rtol=1e-5)
    try:
        import ovito.io
    except ImportError:
        return
    data = ovito.io.import_file(str(tmp_path / "data" / "sample_000000.data")).compute()
    # A data file has no boundary flags (LAMMPS's `boundary` command sets them): OVITO
    # takes every side as periodic; the x side is the period.
    np.testing.assert_allclose(data.cell[0, 0], NX * r0, rtol=1e-6)
    assert data.particles.bonds.count == s["n_bonds"]
    pos = data.particles["Position"][...]
    topo = data.particles.bonds["Topology"][...]
    vec = pos[topo[:, 1]] - pos[topo[:, 0]]
    vec[:, 0] -= NX * r0 * np.round(vec[:, 0] / (NX * r0))
    np.testing.assert_allclose(np.linalg.norm(vec, axis=1), r0, rtol=1e-4)


def test_pandas_reads_the_tables_as_in_2d(fcc_dir, summary):
    """bonds.csv, timeseries.csv and fragments.csv of a 3D run, read by pandas: the 2D
    columns, the broken bonds with their steps, the counts by direction."""
    import pandas as pd

    bonds = pd.read_csv(fcc_dir / "bonds.csv", keep_default_na=False, dtype={"orientation": str})
    assert list(bonds.columns) == ["bond", "p", "q", "orientation", "class", "prebroken", "break_step"]
    assert len(bonds) == summary["n_bonds"] and (bonds.p < bonds.q).all()
    assert set(bonds.orientation) == {"0", "p60", "m60", "layer"}
    broken = bonds[bonds.break_step != ""]
    assert len(broken) == summary["n_broken"] > 0
    by_dir = broken.orientation.value_counts().to_dict()
    assert by_dir == {k: v for k, v in summary["n_broken_by_orientation"].items() if v}
    ts = pd.read_csv(fcc_dir / "timeseries.csv")
    last = ts.iloc[-1]
    assert last.n_broken == summary["n_broken"]
    assert sum(last[f"n_broken_{o}"] for o in ["0", "p60", "m60", "layer"]) == last.n_broken
    frags = pd.read_csv(fcc_dir / "fragments.csv")
    assert (frags["size"] * frags["count"]).sum() == N
