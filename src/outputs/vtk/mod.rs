//! VTK XML exports for ParaView, VTK and meshio: one UnstructuredGrid per frame
//! (`vtk/frame_STEP.vtu`) and a collection (`vtk/run.pvd`) listing each frame with its
//! physical time, so that ParaView opens a run as one animation in physical time.
//!
//! Each `.vtu` holds the particles at their current positions as points, the bonds as
//! `VTK_LINE` cells (cell `b` is bond `b` of `bonds.csv`) and then one `VTK_VERTEX` cell per
//! particle (so that the particles show as points). Every array is a plain `DataArray` in
//! ASCII, so every reader shows all of them. Units are in the names: lengths in
//! micrometres (`_um`), velocities in m/s (`_m_per_s`), time in nanoseconds (`_ns`; the
//! `.pvd` timesteps and the `TimeValue` field are in ns too).
//!
//! Point data: `id` (1-based, as in the trajectories), `displacement_um`,
//! `velocity_m_per_s` (3 components, z = 0), `speed_m_per_s`, `broken_bonds` (broken bonds
//! touching the particle, pre-broken included) and `grain` (0 without grains).
//! Cell data, on the bond cells: `bond` (0-based index of `bonds.csv`), `bond_class` (index
//! of the class: 0 matrix, then grain boundary and the other classes as in `summary.json`),
//! `broken` (1 if broken at this frame, pre-broken included) and `break_step` (-1 intact
//! at this frame, 0 pre-broken, else the step it broke at); on the particle cells `bond`,
//! `bond_class` and `break_step` are -1 and `broken` is 0.
//! Field data: `TimeValue` and `time_ns` (the frame's time, ns) and `step`.
//!
//! A periodic strip's wrap bonds (between the last and first column) would cross the
//! whole sample as lines: each instead ends at an image of its far particle, one period
//! over, beside the near one. The images are points after the particles, with their
//! particle's data (its `id` too); they have no vertex cell.

use std::fmt;
use std::path::Path;

mod xml;

pub(crate) use self::xml::{
    data_array, pvd_of, pvd_of_files, step_time_ns, write_cell_data, write_offsets_and_types,
    write_vtu_start,
};
use crate::engine::Frame;
use crate::error::{Error, Result};
use crate::outputs::export::broken_per_particle;
use crate::outputs::files::write_text_atomic;
use crate::outputs::write_atomic;
use crate::sample::Sample;

/// The folder of the VTK files inside a run's directory.
pub const DIR: &str = "vtk";
/// The collection of all frames, inside [`DIR`].
pub const COLLECTION: &str = "run.pvd";
const UM: f64 = 1e6;

/// The file name of the frame at `step`, inside [`DIR`].
pub fn frame_file(step: u32) -> String {
    format!("frame_{step:06}.vtu")
}

/// Whether `name`, in [`DIR`], is a file brittle writes (or wrote, the legacy `.vtk`).
pub fn is_ours(name: &str) -> bool {
    name == COLLECTION
        || name == crate::outputs::fcc_crack_surface::COLLECTION
        || (name.starts_with("frame_") && (name.ends_with(".vtu") || name.ends_with(".vtk")))
        || (name.starts_with("cracks_") && name.ends_with(".vtu"))
}

/// Time of `step` in nanoseconds, to 13 significant digits (so that 250 steps of 0.1 ns
/// read 25, not 25.000000000000004).
fn time_ns(sample: &Sample, step: u32) -> f64 {
    step_time_ns(sample.dt, step)
}

/// The points of a frame: the particles that exist, then one image per wrap bond.
struct Points {
    /// The particle each point shows.
    particle: Vec<usize>,
    /// Its shift along x from the particle's position, m (0 but for images).
    shift: Vec<f64>,
    /// The point of each particle (`u32::MAX` for absent sites).
    of_particle: Vec<u32>,
    /// The image point a wrap bond's far end is drawn at, by bond (`u32::MAX`: none).
    image: Vec<u32>,
}

impl Points {
    fn of(sample: &Sample) -> Self {
        let l = &sample.lattice;
        let particle = l.present_list();
        let mut of_particle = vec![u32::MAX; l.n_particles()];
        for (k, &p) in particle.iter().enumerate() {
            of_particle[p] = k as u32;
        }
        let mut pts = Points {
            shift: vec![0.0; particle.len()],
            particle,
            of_particle,
            image: vec![u32::MAX; if l.periodic_x { l.n_bonds() } else { 0 }],
        };
        let period = l.nx as f64 * l.spacing;
        for b in (0..pts.image.len()).filter(|&b| l.wraps(b)) {
            let (p, q) = (l.bonds[b].p as usize, l.bonds[b].q as usize);
            // q's image on p's side of the seam.
            let side = if l.site(q)[0] < l.site(p)[0] {
                1.0
            } else {
                -1.0
            };
            pts.image[b] = pts.particle.len() as u32;
            pts.particle.push(q);
            pts.shift.push(side * period);
        }
        pts
    }
}

/// [`data_array`] over the particles `listed` (those that exist), by particle index.
fn particle_array<W: fmt::Write>(
    out: &mut W,
    ty: &str,
    name: &str,
    components: usize,
    listed: &[usize],
    mut value: impl FnMut(&mut W, usize),
) {
    data_array(out, ty, name, components, listed.len(), |o, k| {
        value(o, listed[k])
    });
}

/// One frame as a VTK XML UnstructuredGrid (see the module's documentation).
pub fn vtu_frame(sample: &Sample, f: &Frame) -> String {
    let mut out = String::new();
    write_vtu_frame(&mut out, sample, f);
    out
}

/// [`vtu_frame`] written to `out` as it is made.
pub fn write_vtu_frame<W: fmt::Write>(out: &mut W, sample: &Sample, f: &Frame) {
    let l = &sample.lattice;
    let (n, nb) = (l.n_present(), l.n_bonds());
    let pts = Points::of(sample);
    let t = time_ns(sample, f.step);
    let comment = format!(
        "brittle step {} at {t} ns: lengths in um, velocities in m/s, time in ns",
        f.step
    );
    write_vtu_start(out, &comment, (t, f.step), pts.particle.len(), nb + n);
    point_data(out, sample, f, &pts);
    cell_data(out, sample, f);
    points_and_cells(out, sample, f, &pts);
    let _ = out.write_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
}

/// The per-point arrays (an image has its particle's values).
fn point_data<W: fmt::Write>(out: &mut W, sample: &Sample, f: &Frame, pts: &Points) {
    let micro = &sample.microstructure;
    let listed = &pts.particle;
    let per_particle = broken_per_particle(sample, &f.break_steps);
    let grain = |p: usize| micro.grain_of_particle.as_ref().map_or(0, |g| g[p]);
    let (ux, uy, vx, vy) = (&f.state.ux, &f.state.uy, &f.state.vx, &f.state.vy);
    let _ = out.write_str("<PointData>\n");
    particle_array(out, "Int32", "id", 1, listed, |o, p| {
        let _ = write!(o, "{}", p + 1);
    });
    particle_array(out, "Float64", "displacement_um", 3, listed, |o, p| {
        let _ = write!(o, "{:.6e} {:.6e} 0", ux[p] * UM, uy[p] * UM);
    });
    particle_array(out, "Float64", "velocity_m_per_s", 3, listed, |o, p| {
        let _ = write!(o, "{:.6e} {:.6e} 0", vx[p], vy[p]);
    });
    particle_array(out, "Float64", "speed_m_per_s", 1, listed, |o, p| {
        let _ = write!(o, "{:.6e}", vx[p].hypot(vy[p]));
    });
    particle_array(out, "Int32", "broken_bonds", 1, listed, |o, p| {
        let _ = write!(o, "{}", per_particle[p]);
    });
    particle_array(out, "Int32", "grain", 1, listed, |o, p| {
        let _ = write!(o, "{}", grain(p));
    });
    let _ = out.write_str("</PointData>\n");
}

/// The per-cell arrays: cells 0..nb are the bonds, nb..nb + n the particles.
fn cell_data<W: fmt::Write>(out: &mut W, sample: &Sample, f: &Frame) {
    write_cell_data(
        out,
        sample.lattice.n_present(),
        &sample.microstructure.bond_class,
        &f.break_steps,
    );
}

/// The current positions, and the cells: bonds as lines, then particles as vertices.
fn points_and_cells<W: fmt::Write>(out: &mut W, sample: &Sample, f: &Frame, pts: &Points) {
    let l = &sample.lattice;
    let (n, nb) = (l.n_present(), l.n_bonds());
    let point = &pts.of_particle;
    let (ux, uy) = (&f.state.ux, &f.state.uy);
    let _ = out.write_str("<Points>\n");
    data_array(
        out,
        "Float64",
        "position_um",
        3,
        pts.particle.len(),
        |o, k| {
            let p = pts.particle[k];
            let x = l.site(p);
            let x0 = x[0] + pts.shift[k];
            let _ = write!(o, "{:.6} {:.6} 0", (x0 + ux[p]) * UM, (x[1] + uy[p]) * UM);
        },
    );
    let _ = out.write_str("</Points>\n<Cells>\n");
    data_array(out, "Int64", "connectivity", 1, nb + n, |o, c| {
        let _ = if c < nb {
            let b = l.bonds[c];
            let far = match pts.image.get(c) {
                Some(&i) if i != u32::MAX => i,
                _ => point[b.q as usize],
            };
            write!(o, "{} {}", point[b.p as usize], far)
        } else {
            write!(o, "{}", c - nb)
        };
    });
    write_offsets_and_types(out, nb, n);
    let _ = out.write_str("</Cells>\n");
}

/// The ParaView collection of the frames at `steps`: each frame's file with its time in
/// nanoseconds.
pub fn pvd(sample: &Sample, steps: &[u32]) -> String {
    pvd_of(sample.dt, steps)
}

/// The VTK files of a run: a `.vtu` at each frame, the `.pvd` at the end.
#[derive(Default)]
pub struct VtkSeries {
    steps: Vec<u32>,
}

impl VtkSeries {
    /// Writes `vtk/frame_STEP.vtu` for `frame` into the run's `dir`.
    pub fn write_frame(&mut self, dir: &Path, sample: &Sample, frame: &Frame) -> Result<()> {
        let d = dir.join(DIR);
        std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
        write_text_atomic(&d.join(frame_file(frame.step)), |out| {
            write_vtu_frame(out, sample, frame)
        })?;
        self.steps.push(frame.step);
        Ok(())
    }

    /// Writes `vtk/run.pvd` listing the frames written, if any.
    pub fn finish(&self, dir: &Path, sample: &Sample) -> Result<()> {
        if self.steps.is_empty() {
            return Ok(());
        }
        write_atomic(
            &dir.join(DIR).join(COLLECTION),
            pvd(sample, &self.steps).as_bytes(),
        )
    }
}

#[cfg(test)]
mod tests;
