//! Exports that OVITO and ParaView read without conversion: an extended-XYZ trajectory,
//! and a LAMMPS-style text dump (the VTK XML files are in [`crate::outputs::vtk`]).
//!
//! Lengths are in micrometres (positions and displacements), velocities in m/s.

use std::fmt::Write as _;

use crate::engine::{Frame, INTACT};
use crate::error::{Error, Result};
use crate::sample::Sample;

/// Export formats of `--export`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Extended XYZ trajectory (`trajectory.xyz`).
    Xyz,
    /// LAMMPS text dump (`trajectory.dump`).
    Dump,
    /// VTK XML per frame (`vtk/frame_STEP.vtu`) and their collection (`vtk/run.pvd`).
    Vtk,
}

impl std::str::FromStr for Format {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "xyz" => Ok(Format::Xyz),
            "dump" | "lammps" => Ok(Format::Dump),
            "vtk" | "vtu" => Ok(Format::Vtk),
            other => Err(Error::config(
                "--export",
                format!("unknown format {other:?}; allowed: xyz, dump, vtk"),
            )),
        }
    }
}

const UM: f64 = 1e6;

/// Broken bonds (pre-broken included) touching each particle.
pub fn broken_per_particle(sample: &Sample, break_steps: &[u32]) -> Vec<u32> {
    let mut n = vec![0u32; sample.lattice.n_particles()];
    for (b, bond) in sample.lattice.bonds.iter().enumerate() {
        if break_steps[b] != INTACT {
            n[bond.p as usize] += 1;
            n[bond.q as usize] += 1;
        }
    }
    n
}

fn grain(sample: &Sample, p: usize) -> u32 {
    sample
        .microstructure
        .grain_of_particle
        .as_ref()
        .map_or(0, |g| g[p])
}

/// Current position of particle `p`, micrometres.
fn position(sample: &Sample, f: &Frame, p: usize) -> [f64; 2] {
    let x = sample.lattice.site(p);
    [(x[0] + f.state.ux[p]) * UM, (x[1] + f.state.uy[p]) * UM]
}

/// What the particle exports hold for one particle, in their units.
struct ParticleRow {
    /// 1-based id.
    id: usize,
    /// Current position, um.
    pos: [f64; 2],
    /// Displacement, um.
    disp: [f64; 2],
    /// Velocity, m/s.
    vel: [f64; 2],
    /// Broken bonds touching it.
    broken: u32,
    /// Grain id (0 without grains).
    grain: u32,
}

fn particle_rows<'a>(sample: &'a Sample, f: &'a Frame) -> impl Iterator<Item = ParticleRow> + 'a {
    let nb = broken_per_particle(sample, &f.break_steps);
    (0..sample.lattice.n_particles()).map(move |p| ParticleRow {
        id: p + 1,
        pos: position(sample, f, p),
        disp: [f.state.ux[p] * UM, f.state.uy[p] * UM],
        vel: [f.state.vx[p], f.state.vy[p]],
        broken: nb[p],
        grain: grain(sample, p),
    })
}

/// Appends one frame of an extended-XYZ trajectory (OVITO: File > Load File).
pub fn xyz_frame(out: &mut String, sample: &Sample, f: &Frame) {
    let n = sample.lattice.n_particles();
    let [ex, ey] = sample.lattice.extent();
    let _ = writeln!(out, "{n}");
    let _ = writeln!(
        out,
        "Lattice=\"{:.6} 0 0 0 {:.6} 0 0 0 {:.6}\" Properties=id:I:1:pos:R:3:displacement:R:3:velocity:R:3:broken_bonds:I:1:grain:I:1 Time={:.6} step={} units=\"um, m/s, ns\" pbc=\"F F F\"",
        (ex + sample.lattice.spacing) * UM,
        (ey + sample.lattice.spacing) * UM,
        sample.lattice.spacing * UM,
        f.step as f64 * sample.dt * 1e9,
        f.step
    );
    for r in particle_rows(sample, f) {
        let _ = writeln!(
            out,
            "{} {:.6} {:.6} 0 {:.6e} {:.6e} 0 {:.6e} {:.6e} 0 {} {}",
            r.id, r.pos[0], r.pos[1], r.disp[0], r.disp[1], r.vel[0], r.vel[1], r.broken, r.grain
        );
    }
}

/// Appends one frame of a LAMMPS text dump (`ITEM:` sections; OVITO reads it directly).
pub fn dump_frame(out: &mut String, sample: &Sample, f: &Frame) {
    let n = sample.lattice.n_particles();
    let [ex, ey] = sample.lattice.extent();
    let s = sample.lattice.spacing * UM;
    let _ = writeln!(
        out,
        "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}",
        f.step
    );
    let _ = writeln!(
        out,
        "ITEM: BOX BOUNDS ff ff pp\n{:.6} {:.6}\n{:.6} {:.6}\n{:.6} {:.6}",
        -s,
        ex * UM + s,
        -s,
        ey * UM + s,
        -0.5 * s,
        0.5 * s
    );
    let _ = writeln!(
        out,
        "ITEM: ATOMS id type x y z dx dy vx vy broken_bonds grain"
    );
    for r in particle_rows(sample, f) {
        let _ = writeln!(
            out,
            "{} 1 {:.6} {:.6} 0 {:.6e} {:.6e} {:.6e} {:.6e} {} {}",
            r.id, r.pos[0], r.pos[1], r.disp[0], r.disp[1], r.vel[0], r.vel[1], r.broken, r.grain
        );
    }
}
