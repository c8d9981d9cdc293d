"""brittle's LAMMPS files read by LAMMPS itself (the PyPI wheel)."""

import pytest

lammps = pytest.importorskip("lammps", reason="the lammps module is not installed")


def open_lammps():
    return lammps.lammps(cmdargs=["-log", "none", "-screen", "none"])


def test_lammps_reads_the_dump(run_dir, summary):
    """read_dump takes every frame of trajectory.dump, positions and velocities."""
    dump = run_dir / "trajectory.dump"
    lmp = open_lammps()
    # A box and atoms to read into: the dump's first frame sets both.
    lmp.commands_string(
        """
        units micro
        atom_style atomic
        region box block -1 1 -1 1 -1 1
        create_box 1 box
        mass 1 1.0
        """
    )
    lmp.command(f"read_dump {dump} 5000 x y z vx vy vz box yes add yes")
    assert lmp.get_natoms() == summary["n_particles"]
    v = lmp.numpy.extract_atom("v")
    assert abs(v[:, :2]).max() > 0, "velocities after the pulse are zero"
