//! Optional outputs of a run: crack maps at chosen steps and their panel, an animated GIF,
//! field pictures, and exports for OVITO, ASE, LAMMPS and ParaView.

use std::path::Path;

use crate::engine::{Frame, RunRecord};
use crate::error::{Error, Result};
use crate::outputs::crackmap::ColorBy;
use crate::outputs::export::{Format, ParticleFrames};
use crate::outputs::fields::{self, Field};
use crate::outputs::frames::{crack_at, crack_gif, panel, panel_scale, save_png};
use crate::outputs::vtk::VtkSeries;
use crate::sample::Sample;

/// Which optional outputs to write.
#[derive(Clone, Debug, Default)]
pub struct Extras {
    /// Steps for crack maps, field pictures and exports.
    pub frames: Vec<u32>,
    /// Field pictures at each frame.
    pub fields: Vec<Field>,
    /// Displacement magnification of field pictures.
    pub magnify: f64,
    /// Export formats, written at each frame.
    pub exports: Vec<Format>,
    /// Whether to write `crack.gif`.
    pub gif: bool,
    /// Colouring of the frames and the GIF (`crack.png` is always by class; with
    /// [`ColorBy::Step`] a `crack_steps.png` is written too).
    pub color_by: ColorBy,
    /// Which bonds `bonds.csv` lists.
    pub bonds: crate::outputs::bonds_table::BondRows,
}

/// `frames/fragments.csv`: per frame step, the fragments then (columns `step,time_ns,
/// n_fragments,largest_fragment`), from the run's final break steps.
pub fn frame_fragments_csv(sample: &Sample, break_steps: &[u32], steps: &[u32]) -> String {
    let mut w = crate::outputs::files::CsvText::new(&[
        "step",
        "time_ns",
        "n_fragments",
        "largest_fragment",
    ]);
    for &s in steps {
        let f = crate::observers::fragments::fragments(&sample.lattice, break_steps, s);
        w.row(&[
            s.to_string(),
            crate::observers::time_ns_text(s, sample.dt),
            f.n_fragments.to_string(),
            f.largest.to_string(),
        ]);
    }
    w.finish()
}

/// Frames gathered for the exports written at the end of the run.
#[derive(Default)]
pub struct Trajectories {
    particles: ParticleFrames,
    vtk: VtkSeries,
}

impl Extras {
    /// Checks the frame steps against a run of `steps` steps; sorts and dedups them.
    pub fn check(&mut self, steps: u32) -> Result<()> {
        if let Some(&bad) = self.frames.iter().find(|&&f| f > steps) {
            return Err(Error::config(
                "--frames",
                format!("steps must be between 0 and run.steps = {steps}, got {bad}"),
            ));
        }
        if !(self.magnify.is_finite() && self.magnify >= 0.0) {
            return Err(Error::config(
                "--magnify",
                format!(
                    "must be a finite factor >= 0, got {}",
                    crate::error::num(self.magnify)
                ),
            ));
        }
        if (!self.fields.is_empty() || !self.exports.is_empty()) && self.frames.is_empty() {
            self.frames.push(steps);
        }
        self.frames.sort_unstable();
        self.frames.dedup();
        Ok(())
    }

    /// Steps at which the run must stop to hand over its state.
    pub fn state_steps(&self) -> Vec<u32> {
        if self.fields.is_empty() && self.exports.is_empty() {
            vec![]
        } else {
            self.frames.clone()
        }
    }

    /// Writes what needs the state at `frame`.
    pub fn on_frame(
        &self,
        dir: &Path,
        sample: &Sample,
        frame: &Frame,
        traj: &mut Trajectories,
    ) -> Result<()> {
        for &field in &self.fields {
            let d = dir.join("fields");
            std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
            fields::render(sample, frame, field, self.magnify)?.write(&d.join(format!(
                "{}_{:06}.png",
                field.name(),
                frame.step
            )))?;
        }
        if self.exports.iter().any(|f| f.is_particles()) {
            traj.particles.push(frame);
        }
        for f in &self.exports {
            match f {
                Format::Xyz | Format::Dump | Format::Data => {}
                Format::Vtk => traj.vtk.write_frame(dir, sample, frame)?,
            }
        }
        Ok(())
    }

    /// Writes what needs only the finished run: crack frames, panel, GIF, trajectories.
    pub fn finish(
        &self,
        dir: &Path,
        sample: &Sample,
        record: &RunRecord,
        traj: Trajectories,
    ) -> Result<()> {
        if !self.frames.is_empty() {
            let d = dir.join("frames");
            std::fs::create_dir_all(&d).map_err(|e| Error::io(&d, e))?;
            // Each frame at its own scale, written and let go; the panel's at a scale that
            // keeps the panel within one picture's area (the same scale for samples of
            // today's size, which it keeps as they are).
            let (own, small) = (6.0, panel_scale(&sample.lattice, self.frames.len(), 6.0));
            let reuse = small >= crate::outputs::canvas::pixel_budget(&sample.lattice, own);
            let mut imgs = Vec::new();
            for &s in &self.frames {
                let img = crack_at(sample, &record.break_steps, s, own, self.color_by)?;
                save_png(&img, &d.join(format!("crack_{s:06}.png")))?;
                imgs.push(match reuse {
                    true => img,
                    false => crack_at(sample, &record.break_steps, s, small, self.color_by)?,
                });
            }
            save_png(&panel(&imgs), &dir.join("crack_panel.png"))?;
            crate::outputs::write_atomic(
                &d.join(crate::outputs::files::FRAME_FRAGMENTS),
                frame_fragments_csv(sample, &record.break_steps, &self.frames).as_bytes(),
            )?;
        }
        if self.color_by == ColorBy::Step {
            let img = crack_at(
                sample,
                &record.break_steps,
                sample.steps,
                8.0,
                ColorBy::Step,
            )?;
            save_png(&img, &dir.join("crack_steps.png"))?;
        }
        if self.gif {
            crack_gif(
                sample,
                &record.break_steps,
                50,
                80,
                self.color_by,
                &dir.join("crack.gif"),
            )?;
        }
        traj.particles.write(dir, sample, &self.exports)?;
        traj.vtk.finish(dir, sample)?;
        Ok(())
    }
}
