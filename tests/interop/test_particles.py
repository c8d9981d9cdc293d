"""The particle exports as ASE and OVITO read them: trajectory.xyz (extended XYZ),
trajectory.dump (LAMMPS text dump) and data/sample_STEP.data (LAMMPS data files), all in
the files' own units (LAMMPS `micro`: um, pg, m/s; XYZ Time in ns, dump TIME in us)."""

import os
import re
import shutil
import subprocess

import ase.io
import numpy as np
import pandas as pd
import pytest
from ase.calculators.lammps import convert

from conftest import FRAMES

N_PARTICLES = 10_100
N_BONDS = 29_899
MASS_PG = 3241.8  # 3.2418e-12 kg
OVITO_REASON = "OVITO's pip module is not installed (tests/interop/run.sh installs it unless BRITTLE_INTEROP_OVITO=0)"


def micro(x, quantity):
    """ASE's units back to the file's LAMMPS `micro` units."""
    return convert(np.asarray(x), quantity, "ASE", "micro")


@pytest.fixture(scope="module")
def dt_s(summary):
    return summary["config"]["run"]["dt"]


@pytest.fixture(scope="module")
def bonds(run_dir):
    return pd.read_csv(run_dir / "bonds.csv")


@pytest.fixture(scope="module")
def broken_by(bonds):
    """Bonds broken by each frame's step per bonds.csv: (during the run, in all)."""
    pre = bonds["prebroken"] == 1
    out = {}
    for s in FRAMES:
        during = (~pre & bonds["break_step"].notna() & (bonds["break_step"] <= s)).sum()
        out[s] = (int(during), int(during + pre.sum()))
    return out


@pytest.fixture(scope="module")
def xyz(run_dir):
    return ase.io.read(run_dir / "trajectory.xyz", index=":", format="extxyz")


@pytest.fixture(scope="module")
def dump(run_dir):
    # ASE converts from `metal` unless told: the dump says `ITEM: UNITS micro`.
    text = (run_dir / "trajectory.dump").read_text()
    assert text.startswith("ITEM: UNITS\nmicro\n")
    return ase.io.read(run_dir / "trajectory.dump", index=":", format="lammps-dump-text", units="micro")


def data_path(run_dir, step):
    return run_dir / "data" / f"sample_{step:06d}.data"


# ---------------------------------------------------------------- ASE: extended XYZ


def test_xyz_frames_steps_times_species_and_box(xyz, dt_s):
    assert len(xyz) == len(FRAMES)
    cell0, origin0 = xyz[0].cell.array, xyz[0].info["Origin"]
    for a, step in zip(xyz, FRAMES):
        assert len(a) == N_PARTICLES
        assert a.info["step"] == step
        assert a.info["Time"] == pytest.approx(step * dt_s * 1e9)
        assert a.info["time_unit"] == "ns" and a.info["length_unit"] == "um"
        assert set(a.get_chemical_symbols()) == {"Al"}
        assert not a.pbc.any()
        # One box for the whole trajectory, holding every particle at every frame.
        np.testing.assert_array_equal(a.cell.array, cell0)
        np.testing.assert_array_equal(a.info["Origin"], origin0)
        lo, hi = origin0, origin0 + np.diag(cell0)
        assert (a.positions > lo).all() and (a.positions < hi).all(), f"step {step}"
        np.testing.assert_array_equal(a.arrays["id"], np.arange(1, N_PARTICLES + 1))
        np.testing.assert_allclose(a.get_masses(), MASS_PG)
        for name in ["velo", "radius", "displacement", "broken_bonds", "grain"]:
            assert name in a.arrays, name


def test_xyz_velocities_from_momenta_and_masses(xyz):
    for a, step in zip(xyz, FRAMES):
        v = a.get_velocities()
        np.testing.assert_allclose(v, a.arrays["velo"], rtol=1e-5, atol=1e-9)
        if step == 0:
            assert not v.any()
        else:
            assert np.abs(v).max() > 1.0, f"step {step}: the pulse moves particles (m/s)"


def test_xyz_broken_bonds_per_frame(xyz, broken_by, summary):
    for a, step in zip(xyz, FRAMES):
        during, total = broken_by[step]
        assert (a.info["n_broken"], a.info["n_broken_total"]) == (during, total)
        assert a.arrays["broken_bonds"].sum() == 2 * total
    assert xyz[-1].info["n_broken"] == summary["n_broken"] > 0
    assert xyz[-1].info["n_broken_total"] == summary["n_broken_total"]


# ---------------------------------------------------------------- ASE: LAMMPS dump


def test_dump_matches_xyz_box_positions_and_velocities(dump, xyz):
    assert len(dump) == len(FRAMES)
    for d, a, step in zip(dump, xyz, FRAMES):
        assert d.info["timestep"] == step
        assert len(d) == N_PARTICLES
        assert set(d.get_chemical_symbols()) == {"Al"}
        assert list(d.pbc) == [False, False, True]
        np.testing.assert_allclose(micro(d.cell.array, "distance"), a.cell.array, atol=1e-9)
        np.testing.assert_allclose(micro(d.get_celldisp().ravel(), "distance"), a.info["Origin"], atol=1e-9)
        np.testing.assert_allclose(micro(d.positions, "distance"), a.positions, atol=1e-6)
        np.testing.assert_allclose(micro(d.get_velocities(), "velocity"), a.get_velocities(), rtol=1e-5, atol=1e-9)
        np.testing.assert_array_equal(d.arrays["i_broken_bonds"], a.arrays["broken_bonds"])
        np.testing.assert_array_equal(d.arrays["i_grain"], a.arrays["grain"])
        np.testing.assert_allclose(d.arrays["c_disp[1]"], a.arrays["displacement"][:, 0], rtol=1e-5, atol=1e-9)
        disp = np.column_stack([d.arrays[f"c_disp[{k}]"] for k in (1, 2, 3)])
        np.testing.assert_allclose(d.arrays["c_disp[4]"], np.linalg.norm(disp, axis=1), rtol=1e-5, atol=1e-6)


def test_dump_times_in_microseconds(run_dir, dt_s):
    text = (run_dir / "trajectory.dump").read_text()
    times = [float(t) for t in re.findall(r"ITEM: TIME\n(\S+)\n", text)]
    steps = [int(t) for t in re.findall(r"ITEM: TIMESTEP\n(\S+)\n", text)]
    assert steps == FRAMES
    np.testing.assert_allclose(times, np.array(FRAMES) * dt_s * 1e6)


# ---------------------------------------------------------------- ASE: LAMMPS data files


def bond_types(atoms):
    """Bond types of every bond in ASE's per-atom `bonds` strings ('j(t),k(t)' or '_')."""
    return [int(t) for s in atoms.arrays["bonds"] if s != "_" for t in re.findall(r"\((\d+)\)", s)]


@pytest.mark.parametrize("i", range(len(FRAMES)))
def test_data_file_in_ase(run_dir, xyz, broken_by, i):
    step = FRAMES[i]
    d = ase.io.read(
        data_path(run_dir, step), format="lammps-data", atom_style="bond", units="micro", Z_of_type={1: 13}
    )
    a = xyz[i]
    assert len(d) == N_PARTICLES
    types = bond_types(d)
    assert len(types) == N_BONDS
    # Bond types: 1 matrix, then `broken` last (the reference sample has one class).
    assert types.count(2) == broken_by[step][1] and set(types) <= {1, 2}
    np.testing.assert_allclose(micro(d.get_masses(), "mass"), MASS_PG)
    np.testing.assert_allclose(micro(d.positions, "distance"), a.positions, atol=1e-6)
    np.testing.assert_allclose(micro(d.get_velocities(), "velocity"), a.get_velocities(), rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(micro(d.cell.array, "distance"), a.cell.array, atol=1e-9)
    header = data_path(run_dir, step).read_text().split("\n\n")[1]
    assert header == f"{N_PARTICLES} atoms\n1 atom types\n{N_BONDS} bonds\n2 bond types"


# ---------------------------------------------------------------- LAMMPS


def test_lammps_read_data_takes_the_data_file(run_dir, xyz, broken_by, tmp_path):
    """LAMMPS itself reads the last frame's data file and writes it back as a dump."""
    lmp = os.environ.get("BRITTLE_LMP") or shutil.which("lmp")
    if not lmp:
        pytest.skip("no LAMMPS binary: set BRITTLE_LMP (e.g. the `lmp` of PyPI's lammps[mpi]) or put lmp on PATH")
    step = FRAMES[-1]
    script = f"""units micro
dimension 2
boundary f f p
atom_style bond
read_data {data_path(run_dir, step)}
print "COUNTS $(atoms) $(bonds)"
write_dump all custom {tmp_path}/lmp.dump id type x y z vx vy vz modify sort id units yes element Al format float %.10g
"""
    (tmp_path / "in.check").write_text(script)
    out = subprocess.run([lmp, "-in", "in.check", "-log", "none"], cwd=tmp_path, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert f"COUNTS {N_PARTICLES} {N_BONDS}" in out.stdout
    # read_data warns of nothing (write_dump before a run always warns of that).
    warnings = [w for w in out.stdout.splitlines() if "WARNING" in w and "write_dump" not in w]
    assert "ERROR" not in out.stdout and not warnings, out.stdout
    d = ase.io.read(tmp_path / "lmp.dump", format="lammps-dump-text", units="micro")
    np.testing.assert_allclose(micro(d.positions, "distance"), xyz[-1].positions, atol=1e-5)
    np.testing.assert_allclose(micro(d.get_velocities(), "velocity"), xyz[-1].get_velocities(), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(micro(d.get_celldisp().ravel(), "distance"), xyz[-1].info["Origin"])


# ---------------------------------------------------------------- OVITO


@pytest.fixture(scope="module")
def ovito_io():
    pytest.importorskip("ovito", reason=OVITO_REASON)
    import ovito.io

    return ovito.io


def ovito_frames(ovito_io, path):
    p = ovito_io.import_file(str(path))
    assert p.source.num_frames == len(FRAMES)
    return [p.compute(f) for f in range(len(FRAMES))]


def test_ovito_reads_xyz_and_dump_alike(ovito_io, run_dir, xyz, dt_s):
    fx = ovito_frames(ovito_io, run_dir / "trajectory.xyz")
    fd = ovito_frames(ovito_io, run_dir / "trajectory.dump")
    for x, d, a, step in zip(fx, fd, xyz, FRAMES):
        assert x.particles.count == d.particles.count == N_PARTICLES
        assert x.attributes["step"] == d.attributes["Timestep"] == step
        assert x.attributes["Time"] == pytest.approx(step * dt_s * 1e9)
        assert d.attributes["Time"] == pytest.approx(step * dt_s * 1e6)
        np.testing.assert_allclose(x.cell[...], d.cell[...], atol=1e-9)
        assert tuple(x.cell.pbc) == (False, False, False) and tuple(d.cell.pbc) == (False, False, True)
        for data in (x, d):
            assert [t.name for t in data.particles.particle_types.types] == ["Al"]
            np.testing.assert_array_equal(data.particles["Particle Identifier"][...], np.arange(1, N_PARTICLES + 1))
            np.testing.assert_allclose(data.particles["Velocity"][...], a.get_velocities(), rtol=1e-5, atol=1e-9)
            pos = data.particles["Position"][...]
            lo = data.cell[:, 3]
            hi = lo + np.diag(data.cell[:, :3])
            assert (pos > lo).all() and (pos < hi).all(), f"step {step}"
        np.testing.assert_array_equal(x.particles["broken_bonds"][...], d.particles["i_broken_bonds"][...])
        assert "Radius" in x.particles and "displacement" in x.particles and "c_disp[4]" in d.particles
    assert np.abs(fx[-1].particles["Velocity"][...]).max() > 1.0


@pytest.mark.parametrize("i", [0, len(FRAMES) - 1])
def test_ovito_reads_the_data_file(ovito_io, run_dir, xyz, broken_by, i):
    step = FRAMES[i]
    data = ovito_io.import_file(str(data_path(run_dir, step))).compute()
    assert data.particles.count == N_PARTICLES
    assert data.particles.bonds.count == N_BONDS
    btype = data.particles.bonds.bond_types
    assert [t.name for t in btype.types] == ["matrix", "broken"]
    assert (btype[...] == 2).sum() == broken_by[step][1]
    assert [t.name for t in data.particles.particle_types.types] == ["Al"]
    np.testing.assert_allclose(data.particles["Mass"][...], MASS_PG)
    np.testing.assert_allclose(data.particles["Position"][...], xyz[i].positions, atol=1e-6)
    np.testing.assert_allclose(data.particles["Velocity"][...], xyz[i].get_velocities(), rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(data.cell[:, 3], xyz[i].info["Origin"], atol=1e-9)
