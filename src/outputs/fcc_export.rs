//! The particle exports of an FCC run, in the formats and units of the 2D ones
//! ([`crate::outputs::export`], [`crate::outputs::vtk`]) with a real z: the extended-XYZ
//! trajectory (`trajectory.xyz`: ASE, OVITO), the LAMMPS text dump (`trajectory.dump`),
//! LAMMPS data files (`data/sample_STEP.data`: LAMMPS `read_data`, ASE, OVITO), and a VTK XML UnstructuredGrid per frame with the bonds as lines (`vtk/frame_STEP.vtu`,
//! `vtk/run.pvd`: ParaView, meshio, OVITO). Every face is free (`pbc="F F F"`, dump
//! `ff ff ff`) but with wrapping rows, where x is periodic (`pbc="T F F"`, dump `pp ff ff`)
//! and the box's x side is the period `nx r0` from a quarter r0 left of site 0 (positions
//! are not wrapped: readers wrap particles that have moved across, as in 2D), and in the
//! `.vtu` a bond across the seam ends at an image of its far particle, one period over,
//! beside the near one (points after the particles, with their data). Only present particles are written (a cut shape's absent sites are not);
//! ids stay site index + 1, as in 2D, and the `.vtu` points are the present ones in order.

use std::path::Path;

use crate::engine::INTACT;
use crate::error::{Error, Result};
use crate::outputs::export::{broken_counts_of, short, species_of, Format, PG, UM, XYZ_PROPERTIES};
use crate::outputs::fcc_crack_surface as crack_surface;
use crate::outputs::files::{write_atomic, write_text_atomic};
use crate::outputs::lammps::{data_file_name, labels_of, DATA_DIR, DUMP_COLUMNS, UNITS};
use crate::outputs::vtk::{
    data_array, frame_file, pvd_of, pvd_of_files, step_time_ns, write_cell_data,
    write_offsets_and_types, write_vtu_start, COLLECTION, DIR,
};
use crate::sample_fcc::FccSample;

/// The state of an FCC run at one step.
#[derive(Clone, Debug, PartialEq)]
pub struct FccFrame {
    /// Step.
    pub step: u32,
    /// Displacement of every particle, m.
    pub u: Vec<[f64; 3]>,
    /// Velocity of every particle, m/s.
    pub v: Vec<[f64; 3]>,
    /// Break state of every bond.
    pub break_steps: Vec<u32>,
}

impl FccFrame {
    /// Site `p`'s position in this frame, m.
    pub(crate) fn position(&self, s: &FccSample, p: usize) -> [f64; 3] {
        let x = s.lattice.site(p);
        [0, 1, 2].map(|d| x[d] + self.u[p][d])
    }

    fn grain(s: &FccSample, p: usize) -> u32 {
        s.grains.as_ref().map_or(0, |g| g.ids[p])
    }

    /// Broken bonds (pre-broken included) touching each particle.
    pub fn broken_per_particle(&self, s: &FccSample) -> Vec<u32> {
        let mut n = vec![0; s.lattice.n_particles()];
        for (b, &st) in self.break_steps.iter().enumerate() {
            if st != INTACT {
                for p in s.lattice.bonds[b] {
                    n[p as usize] += 1;
                }
            }
        }
        n
    }
}

/// The exports `--export` asks of an FCC run: `.vtu` files as the frames come, the
/// trajectories at the end (in one box that holds every frame).
pub struct FccExports {
    formats: Vec<Format>,
    kept: Vec<FccFrame>,
    vtk_steps: Vec<u32>,
}

impl FccExports {
    /// Exports in `formats` (all four are written for the FCC lattice).
    pub fn new(formats: &[Format]) -> Result<Self> {
        Ok(FccExports {
            formats: formats.to_vec(),
            kept: Vec::new(),
            vtk_steps: Vec::new(),
        })
    }

    /// Handles the frame `f`: writes its `.vtu`, keeps it for the trajectories.
    pub fn on_frame(&mut self, dir: &Path, s: &FccSample, f: FccFrame) -> Result<()> {
        if self.formats.contains(&Format::Vtk) {
            let d = dir.join(DIR);
            std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
            write_text_atomic(&d.join(frame_file(f.step)), |out| write_vtu(out, s, &f))?;
            write_text_atomic(&d.join(crack_surface::file(f.step)), |out| {
                crack_surface::write(out, s, &f)
            })?;
            self.vtk_steps.push(f.step);
        }
        if self.formats.iter().any(|x| x.is_particles()) {
            self.kept.push(f);
        }
        Ok(())
    }

    /// Writes the trajectories and the `.pvd` collection.
    pub fn finish(&self, dir: &Path, s: &FccSample) -> Result<()> {
        if !self.vtk_steps.is_empty() {
            write_atomic(
                &dir.join(DIR).join(COLLECTION),
                pvd_of(s.dt, &self.vtk_steps).as_bytes(),
            )?;
            write_atomic(
                &dir.join(DIR).join(crack_surface::COLLECTION),
                pvd_of_files(s.dt, &self.vtk_steps, crack_surface::file).as_bytes(),
            )?;
        }
        if self.kept.is_empty() {
            return Ok(());
        }
        let bx = box_holding(s, &self.kept);
        if self.formats.contains(&Format::Xyz) {
            write_text_atomic(&dir.join("trajectory.xyz"), |out| {
                for f in &self.kept {
                    xyz_frame(out, s, f, &bx);
                }
            })?;
        }
        if self.formats.contains(&Format::Dump) {
            write_text_atomic(&dir.join("trajectory.dump"), |out| {
                for (i, f) in self.kept.iter().enumerate() {
                    dump_frame(out, s, f, &bx, i == 0);
                }
            })?;
        }
        if self.formats.contains(&Format::Data) {
            let d = dir.join(DATA_DIR);
            std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
            for f in &self.kept {
                write_text_atomic(&d.join(data_file_name(f.step)), |out| {
                    data_file(out, s, f, &bx)
                })?;
            }
        }
        Ok(())
    }
}

/// The box of every particle at every frame, um, each side rounded outward to a whole r0
/// and widened by r0 (as the 2D exports' box).
fn box_holding(s: &FccSample, frames: &[FccFrame]) -> [[f64; 3]; 2] {
    let r0 = s.lattice.spacing;
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let listed = s.lattice.present_list();
    for f in frames {
        for &p in &listed {
            let x = f.position(s, p);
            for d in 0..3 {
                lo[d] = lo[d].min(x[d]);
                hi[d] = hi[d].max(x[d]);
            }
        }
    }
    let mut bx = [
        lo.map(|v| short(((v / r0).floor() - 1.0) * r0 * UM)),
        hi.map(|v| short(((v / r0).ceil() + 1.0) * r0 * UM)),
    ];
    if s.lattice.periodic_x {
        bx[0][0] = short(-0.25 * r0 * UM);
        bx[1][0] = short((s.lattice.nx as f64 - 0.25) * r0 * UM);
    }
    bx
}

/// The exports' periodic flags: x when the rows wrap.
fn pbc(s: &FccSample) -> (&'static str, &'static str) {
    if s.lattice.periodic_x {
        ("T F F", "pp ff ff")
    } else {
        ("F F F", "ff ff ff")
    }
}

/// The block at frame `f` as a LAMMPS data file (`atom_style bond`), as the 2D one
/// ([`crate::outputs::lammps::data_file`]) with a real z: one atom type, molecule id =
/// grain id + 1 (0 without grains), every bond typed by its class or `broken`.
fn data_file(out: &mut impl std::fmt::Write, s: &FccSample, f: &FccFrame, bx: &[[f64; 3]; 2]) {
    let l = &s.lattice;
    let (n, nb) = (l.n_present(), l.n_bonds());
    let listed = l.present_list();
    let labels = labels_of(s.classes.iter().map(|c| c.name.as_str()));
    let broken_type = labels.len();
    let (n_broken, n_total) = broken_counts_of(&f.break_steps);
    let types: Vec<String> = labels
        .iter()
        .enumerate()
        .map(|(t, l)| format!("{} {l}", t + 1))
        .collect();
    let _ = writeln!(
        out,
        "LAMMPS data file from brittle {}: fcc, step {} (t = {} ns), units {UNITS}, atom_style bond, bond types {}; {n_broken} bonds broken in the run, {n_total} in all",
        env!("CARGO_PKG_VERSION"),
        f.step,
        step_time_ns(s.dt, f.step),
        types.join(", ")
    );
    let _ = writeln!(
        out,
        "\n{n} atoms\n1 atom types\n{nb} bonds\n{broken_type} bond types\n"
    );
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(out, "{} {} {axis}lo {axis}hi", bx[0][k], bx[1][k]);
    }
    let species = species_of(&s.material.name);
    let _ = writeln!(out, "\nAtom Type Labels\n\n1 {species}");
    let _ = writeln!(out, "\nBond Type Labels\n\n{}", types.join("\n"));
    let m = short(s.material.mass * PG);
    let _ = writeln!(out, "\nMasses\n\n1 {m}\n\nAtoms # bond\n");
    let with_grains = s.grains.is_some();
    for &p in &listed {
        let x = f.position(s, p).map(|v| v * UM);
        let mol = if with_grains {
            FccFrame::grain(s, p) + 1
        } else {
            0
        };
        let _ = writeln!(out, "{} {mol} 1 {:.6} {:.6} {:.6}", p + 1, x[0], x[1], x[2]);
    }
    let _ = writeln!(out, "\nVelocities\n");
    for &p in &listed {
        let v = f.v[p];
        let _ = writeln!(out, "{} {:.6e} {:.6e} {:.6e}", p + 1, v[0], v[1], v[2]);
    }
    let _ = writeln!(out, "\nBonds\n");
    for (b, [p, q]) in l.bonds.iter().enumerate() {
        let t = if f.break_steps[b] == INTACT {
            s.bond_class[b] as usize + 1
        } else {
            broken_type
        };
        let _ = writeln!(out, "{} {t} {} {}", b + 1, p + 1, q + 1);
    }
}

/// One extended-XYZ frame, with the 2D exports' properties.
fn xyz_frame(out: &mut impl std::fmt::Write, s: &FccSample, f: &FccFrame, bx: &[[f64; 3]; 2]) {
    let [lo, hi] = bx;
    let (n_broken, n_total) = broken_counts_of(&f.break_steps);
    let _ = writeln!(out, "{}", s.lattice.n_present());
    let _ = writeln!(
        out,
        "Lattice=\"{} 0 0 0 {} 0 0 0 {}\" Origin=\"{} {} {}\" Properties={XYZ_PROPERTIES} \
         Time={} step={} n_broken={n_broken} n_broken_total={n_total} lattice_kind=fcc \
         time_unit=ns length_unit=um velocity_unit=m/s mass_unit=pg momentum_unit=pg*m/s pbc=\"{}\"",
        short(hi[0] - lo[0]),
        short(hi[1] - lo[1]),
        short(hi[2] - lo[2]),
        lo[0],
        lo[1],
        lo[2],
        step_time_ns(s.dt, f.step),
        f.step,
        pbc(s).0
    );
    let species = species_of(&s.material.name);
    let m = short(s.material.mass * PG);
    let radius = short(0.5 * s.lattice.spacing * UM);
    let per = f.broken_per_particle(s);
    for p in s.lattice.present_list() {
        let (broken, x) = (per[p], f.position(s, p).map(|v| v * UM));
        let [vx, vy, vz] = f.v[p];
        let d = f.u[p].map(|v| v * UM);
        let _ = writeln!(
            out,
            "{species} {:.6} {:.6} {:.6} {vx:.6e} {vy:.6e} {vz:.6e} {m} {:.6e} {:.6e} {:.6e} {} {radius} {:.6e} {:.6e} {:.6e} {broken} {}",
            x[0],
            x[1],
            x[2],
            m * vx,
            m * vy,
            m * vz,
            p + 1,
            d[0],
            d[1],
            d[2],
            FccFrame::grain(s, p),
        );
    }
}

/// One frame of the LAMMPS text dump, with the 2D dump's columns.
fn dump_frame(
    out: &mut impl std::fmt::Write,
    s: &FccSample,
    f: &FccFrame,
    bx: &[[f64; 3]; 2],
    first: bool,
) {
    if first {
        let _ = writeln!(out, "ITEM: UNITS\n{UNITS}");
    }
    let [lo, hi] = bx;
    let _ = writeln!(
        out,
        "ITEM: TIME\n{}\nITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {}\n{} {}\n{} {}\n{} {}\nITEM: ATOMS {DUMP_COLUMNS}",
        short(f.step as f64 * s.dt * 1e6),
        f.step,
        s.lattice.n_present(),
        pbc(s).1,
        lo[0],
        hi[0],
        lo[1],
        hi[1],
        lo[2],
        hi[2]
    );
    let element = species_of(&s.material.name);
    let per = f.broken_per_particle(s);
    for p in s.lattice.present_list() {
        let (broken, x) = (per[p], f.position(s, p).map(|v| v * UM));
        let [vx, vy, vz] = f.v[p];
        let d = f.u[p].map(|v| v * UM);
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let _ = writeln!(
            out,
            "{} 1 {:.6} {:.6} {:.6} {vx:.6e} {vy:.6e} {vz:.6e} {element} {:.6e} {:.6e} {:.6e} {len:.6e} {broken} {}",
            p + 1,
            x[0],
            x[1],
            x[2],
            d[0],
            d[1],
            d[2],
            FccFrame::grain(s, p),
        );
    }
}

/// One frame as a VTK XML UnstructuredGrid: the particles as points, the bonds as
/// `VTK_LINE` cells (cell `b` is bond `b`), then a `VTK_VERTEX` per particle; the arrays
/// of the 2D `.vtu` ([`crate::outputs::vtk`]).
fn write_vtu(out: &mut impl std::fmt::Write, s: &FccSample, f: &FccFrame) {
    let l = &s.lattice;
    let (n, nb) = (l.n_present(), l.n_bonds());
    // Point k is present particle listed[k], then the images of the far ends of the bonds
    // across a periodic seam, each shifted along x (m) beside its near end.
    let mut listed: Vec<(usize, f64)> = l.present_list().into_iter().map(|p| (p, 0.0)).collect();
    let mut point = vec![u32::MAX; l.n_particles()];
    for (k, &(p, _)) in listed.iter().enumerate() {
        point[p] = k as u32;
    }
    let mut far = vec![u32::MAX; nb];
    for b in (0..nb).filter(|&b| l.wraps(b)) {
        let [p, q] = l.bonds[b].map(|x| x as usize);
        let shift = l.site(p)[0] + l.reference_vector(b)[0] - l.site(q)[0];
        far[b] = listed.len() as u32;
        listed.push((q, shift));
    }
    let n_points = listed.len();
    let t = step_time_ns(s.dt, f.step);
    let comment = format!(
        "brittle fcc step {} at {t} ns: lengths in um, velocities in m/s, time in ns",
        f.step
    );
    write_vtu_start(out, &comment, (t, f.step), n_points, nb + n);
    let per = f.broken_per_particle(s);
    let _ = out.write_str("<PointData>\n");
    data_array(out, "Int32", "id", 1, n_points, |o, k| {
        let p = listed[k].0;
        let _ = write!(o, "{}", p + 1);
    });
    data_array(out, "Float64", "displacement_um", 3, n_points, |o, k| {
        let p = listed[k].0;
        let d = f.u[p];
        let _ = write!(o, "{:.6e} {:.6e} {:.6e}", d[0] * UM, d[1] * UM, d[2] * UM);
    });
    data_array(out, "Float64", "velocity_m_per_s", 3, n_points, |o, k| {
        let p = listed[k].0;
        let v = f.v[p];
        let _ = write!(o, "{:.6e} {:.6e} {:.6e}", v[0], v[1], v[2]);
    });
    data_array(out, "Float64", "speed_m_per_s", 1, n_points, |o, k| {
        let p = listed[k].0;
        let v = f.v[p];
        let _ = write!(
            o,
            "{:.6e}",
            (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
        );
    });
    data_array(out, "Int32", "broken_bonds", 1, n_points, |o, k| {
        let p = listed[k].0;
        let _ = write!(o, "{}", per[p]);
    });
    data_array(out, "Int32", "grain", 1, n_points, |o, k| {
        let p = listed[k].0;
        let _ = write!(o, "{}", FccFrame::grain(s, p));
    });
    let _ = out.write_str("</PointData>\n");
    write_cell_data(out, n, &s.bond_class, &f.break_steps);
    let _ = out.write_str("<Points>\n");
    data_array(out, "Float64", "position_um", 3, n_points, |o, k| {
        let (p, shift) = listed[k];
        let mut x = f.position(s, p);
        x[0] += shift;
        let x = x.map(|v| v * UM);
        let _ = write!(o, "{:.6} {:.6} {:.6}", x[0], x[1], x[2]);
    });
    let _ = out.write_str("</Points>\n<Cells>\n");
    data_array(out, "Int64", "connectivity", 1, nb + n, |o, c| {
        let _ = if c < nb {
            let [p, q] = l.bonds[c];
            let q = if far[c] == u32::MAX {
                point[q as usize]
            } else {
                far[c]
            };
            write!(o, "{} {q}", point[p as usize])
        } else {
            write!(o, "{}", c - nb)
        };
    });
    write_offsets_and_types(out, nb, n);
    let _ = out.write_str("</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}
