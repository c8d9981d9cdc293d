//! The [`super::Schedule::Passes`] step: one pass over whole arrays per stage, the
//! engine's step before the one-pass schedule, kept as the baseline of `brittle bench`
//! and as a check that the schedules agree bit for bit.

use super::blocks::split_blocks;
use super::row_kicks::hold_row;
use super::rows::{after_kick, kick, kick_drift, row_bonds};
use super::CpuEngine;
use crate::engine::tension::pull_and_power;
use crate::model::BrokenCounts;
use crate::real::Real;

impl<T: Real> CpuEngine<'_, T> {
    /// One step as stage-by-stage passes over whole arrays (the [`super::Schedule::Passes`]
    /// baseline).
    #[inline(always)]
    pub(super) fn step_in_passes(&mut self) {
        self.begin_stage();
        self.contact_forces();
        let (h, dt) = (self.half_dt_over_m, self.dt);
        let mut broken = BrokenCounts::default();
        let (work, pull) = {
            let sh = shared_of!(self, self.step);
            let work = self.load_work(&sh, None);
            kick_drift(&mut self.vx, &mut self.ux, &self.fx, h, dt);
            kick_drift(&mut self.vy, &mut self.uy, &self.fy, h, dt);
            self.fx.fill(T::ZERO);
            self.fy.fill(T::ZERO);
            let (nx, ny) = (sh.l.nx, sh.l.ny);
            for j in 0..ny {
                let r = j * nx..(j + 1) * nx;
                let (ux, uy) = (&mut self.ux[r.clone()], &mut self.uy[r.clone()]);
                let (vx, vy) = (&mut self.vx[r.clone()], &mut self.vy[r]);
                hold_row(&sh, j, [ux, uy, vx, vy]);
            }
            let whole = 0..sh.l.ny;
            let arrays = [
                &mut self.ux[..],
                &mut self.uy[..],
                &mut self.vx[..],
                &mut self.vy[..],
                &mut self.fx[..],
                &mut self.fy[..],
            ];
            let mut blocks = split_blocks(
                std::slice::from_ref(&whole),
                &sh,
                arrays,
                &mut self.limit,
                &mut self.break_step,
                None,
            );
            let blk = &mut blocks[0];
            for j in 0..sh.l.ny {
                row_bonds(
                    &sh,
                    blk,
                    j,
                    None,
                    &mut self.scratch[0],
                    &mut broken,
                    &mut Vec::new(),
                );
            }
            let f = if sh.load.axis == 0 {
                &mut blk.f.fx
            } else {
                &mut blk.f.fy
            };
            for j in 0..ny {
                for p in sh.load.in_row(j, nx) {
                    f[p] += sh.f_ext;
                }
            }
            for &(p, fx, fy) in sh.contact {
                blk.f.fx[p] += fx;
                blk.f.fy[p] += fy;
            }
            let mut pulls = Vec::new();
            if let Some(g) = &sh.grip {
                let f = if g.axis == 0 { &blk.f.fx } else { &blk.f.fy };
                for j in (0..ny).filter(|&j| g.has_row(j)) {
                    g.pull(j, &f[j * nx..(j + 1) * nx], &mut pulls);
                }
            }
            let pull = pull_and_power(&pulls);
            drop(blocks);
            kick(&mut self.vx, &self.fx, h);
            kick(&mut self.vy, &self.fy, h);
            for j in 0..ny {
                let r = j * nx..(j + 1) * nx;
                after_kick(&sh, j, &mut self.vx[r.clone()], &mut self.vy[r]);
            }
            (work, pull)
        };
        if let Some(w) = work {
            self.external_work += w;
        }
        self.add_grip_work(pull);
        self.disc_kick();
        self.broken.merge(&broken);
        self.step += 1;
    }
}
