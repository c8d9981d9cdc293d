//! The host's part of a batch's observations: the external work (in f64, from the
//! recorded velocities of the impacted particles and the grips' recorded pull and power,
//! step by step in the CPU engine's order), the start of a later tension stage, and the
//! observation built from the counters and energy partials. Pure, shared by the GPU batch
//! and its CPU twin.

use super::discs::Discs;
use super::layout::Params;
use super::layout::COUNTS_PER_REPLICA;
use super::packing::ext_steps;
use super::patches::{ext_width, segment_of, segments, set_segment};
use crate::engine::contact::{initial_work, through_error};
use crate::engine::tension::{grip_particles, start_stage, starting_pull};
use crate::engine::{Observation, State};
use crate::error::{Error, Result};
use crate::lattice::Lattice;
use crate::model::stages::Stages;
use crate::model::{BrokenCounts, Impact};
use crate::sample::Sample;

/// What a batch recorded for the host's work: the loaded particles' velocities along
/// the load from step `e0` on (`[step][replica][entry]`), the rows of the patch
/// changes ([`HostSide::change_rows`]), and the grips' pull and power from step `g0` on
/// (`[step][replica]`).
pub struct Records<'a> {
    /// Velocities of the pulse's steps.
    pub ext_v: &'a [f32],
    /// Their first step.
    pub e0: u32,
    /// Velocities of the next patch at each change.
    pub changes: &'a [f32],
    /// The grips' pull and power.
    pub grips: &'a [[f32; 2]],
    /// Their first step.
    pub g0: u32,
}

/// Per-replica data kept on the host.
struct Replica {
    impact: Impact,
    stages: Stages,
    mass: f64,
    external_work: f64,
    /// The grips' pull (N) and power (W) at the last step whose work is added.
    pull: f64,
    power: f64,
    /// Their values at a later tension stage's start, until its first step's work.
    start_pull: Option<[f64; 2]>,
}

/// What the host keeps of a batch between observations.
pub struct HostSide {
    replicas: Vec<Replica>,
    /// Recorded velocities per step and replica (the widest patch's particles).
    pub width: u32,
    /// The pulse's patches ([`super::patches::segments`]), and the one the batch loads.
    segments: Vec<(u32, crate::model::Impact)>,
    segment: usize,
    /// Steps whose impacted-particle velocities are recorded.
    ext_steps: u32,
    /// Steps whose external work is already added.
    done: u32,
    /// The time step as the GPU has it (rounded to f32), s: the pulse's work.
    dt32: f64,
    /// The time step, s: the grips' work (as the CPU engine adds it).
    dt: f64,
    /// Whether the grips' pull and power are recorded.
    grips: bool,
    /// The lattice, for the start of a later tension stage.
    lattice: Option<Lattice>,
    energy_groups: usize,
    /// Last observed step with a finite state.
    last_finite_step: u32,
    /// The replicas' projectiles, if any stage has one.
    pub discs: Option<Discs>,
}

impl HostSide {
    /// The host side of a batch of `samples` (of one batch key).
    pub fn new(samples: &[&Sample], energy_groups: u32) -> Self {
        let s0 = samples[0];
        let resets = s0.stages.list.iter().skip(1).any(|s| s.tension.is_some());
        let segments = segments(s0);
        HostSide {
            replicas: samples
                .iter()
                .map(|s| Replica {
                    impact: s.impact.clone(),
                    stages: s.stages.clone(),
                    mass: s.material.mass,
                    external_work: initial_work(&s.stages),
                    pull: 0.0,
                    power: 0.0,
                    start_pull: None,
                })
                .collect(),
            width: ext_width(&segments),
            segments,
            segment: 0,
            ext_steps: ext_steps(s0),
            done: 0,
            dt32: s0.dt as f32 as f64,
            dt: s0.dt,
            grips: s0.stages.any_tension(),
            lattice: resets.then(|| s0.lattice.clone()),
            energy_groups: energy_groups as usize,
            last_finite_step: 0,
            discs: Discs::new(samples),
        }
    }

    /// The recorded steps `e0..hi` whose velocities the work up to `step` still needs.
    pub fn ext_pending(&self, step: u32) -> (u32, u32) {
        let hi = step.min(self.ext_steps);
        (self.done.min(hi), hi)
    }

    /// The steps `g0..g1` whose grip records the work up to `step` still needs (none
    /// without a tension test).
    pub fn grip_pending(&self, step: u32) -> (u32, u32) {
        if self.grips && step > self.done {
            (self.done + 1, step + 1)
        } else {
            (0, 0)
        }
    }

    /// The step of the next change of the pulse's patch, if any.
    pub fn next_patch_change(&self) -> Option<u32> {
        self.segments.get(self.segment + 1).map(|s| s.0)
    }

    /// At step `m`, where the pulse's patch changes: moves on to the next patch and writes
    /// its load fields into `p`; whether it did (the batch then uploads `p`).
    pub fn switch_patch(&mut self, m: u32, p: &mut Params) -> bool {
        if self.next_patch_change() != Some(m) {
            return false;
        }
        self.segment += 1;
        set_segment(p, &self.segments, self.segment);
        true
    }

    /// The rows of the patch changes' velocities in the recorded velocities: first row and
    /// rows (after the pulse's steps).
    pub fn change_rows(&self) -> (u32, u32) {
        (self.ext_steps, self.segments.len() as u32 - 1)
    }

    /// Adds the external work of the steps up to `step` not yet added, step by step as
    /// the CPU engine does (the pulse's, then the grips'), from what the batch recorded.
    pub fn add_work(&mut self, step: u32, rec: &Records<'_>) {
        let r = self.replicas.len();
        let w = self.width as usize;
        let seg = &self.segments;
        // The sum of replica i's velocities in row `row` of `v` (from row `v0`) on
        // segment k's patch.
        let sum = |v: &[f32], v0: u32, row: u32, i: usize, k: usize| -> f64 {
            let at = ((row - v0) as usize * r + i) * w;
            v[at..at + seg[k].1.width].iter().map(|&x| x as f64).sum()
        };
        for (i, h) in self.replicas.iter_mut().enumerate() {
            for m in self.done + 1..=step {
                let n = m - 1;
                if let Some(d) = &mut self.discs {
                    for w in d.take_work(i, n) {
                        h.external_work += w;
                    }
                }
                let (k, st) = h.stages.of_step(m);
                if k > 0 && m == st.first + 1 {
                    [h.pull, h.power] = h.start_pull.take().unwrap_or([0.0; 2]);
                }
                let (fa, fb) = (h.impact.force_at(n), h.impact.force_at(m));
                let (ka, kb) = (segment_of(seg, n), segment_of(seg, m));
                if ka == kb {
                    let f_mean = 0.5 * (fa + fb);
                    if n < self.ext_steps && f_mean != 0.0 {
                        let sum_v = sum(rec.ext_v, rec.e0, n, i, ka);
                        h.external_work += f_mean * self.dt32 * sum_v;
                    }
                } else {
                    // Across a change of patch, each patch's half of the trapezoid; the
                    // next patch's velocities at step n are in the change's own row.
                    let on = |f: f64, v: &dyn Fn() -> f64| {
                        if f != 0.0 {
                            0.5 * f * self.dt32 * v()
                        } else {
                            0.0
                        }
                    };
                    let a = on(fa, &|| sum(rec.ext_v, rec.e0, n, i, ka));
                    let b = on(fb, &|| sum(rec.changes, 0, kb as u32 - 1, i, kb));
                    let w = a + b;
                    if w != 0.0 {
                        h.external_work += w;
                    }
                }
                if st.tension.is_some() {
                    let [pull, power] = rec.grips[(m - rec.g0) as usize * r + i].map(|x| x as f64);
                    h.external_work += 0.5 * (h.power + power) * self.dt;
                    (h.pull, h.power) = (pull, power);
                }
            }
        }
        self.done = self.done.max(step);
    }

    /// The start of the tension stage after `step` (its work up to `step` added): every
    /// replica's velocities `v` (`n` particles each) are reset as the CPU engine resets
    /// them ([`start_stage`]) and the change of kinetic energy counted as work; the
    /// grips' pull and power from there ([`starting_pull`]) from the forces `f` at
    /// `step`. Returns the grips' starting displacements along the axis from `u`,
    /// `stride` per replica.
    pub fn start_stage(
        &mut self,
        step: u32,
        (u, f): (&[[f32; 2]], &[[f32; 2]]),
        v: &mut [[f32; 2]],
        n: usize,
        stride: usize,
    ) -> Vec<f32> {
        let l = self
            .lattice
            .as_ref()
            .expect("a batch with a later tension stage keeps its lattice");
        let mut start = vec![0f32; self.replicas.len() * stride];
        for (i, h) in self.replicas.iter_mut().enumerate() {
            let t = h.stages.of_step(step + 1).1.tension.as_ref();
            let t = t.expect("a stage start resets for a tension test");
            // A projectile taken away at this stage's start, before the reset (as on the CPU).
            if let Some(d) = &mut self.discs {
                for w in d.take_work(i, step) {
                    h.external_work += w;
                }
            }
            let v = &mut v[i * n..(i + 1) * n];
            let mut vx: Vec<f32> = v.iter().map(|x| x[0]).collect();
            let mut vy: Vec<f32> = v.iter().map(|x| x[1]).collect();
            h.external_work += start_stage(t, l, h.mass, &mut vx, &mut vy);
            for (p, v) in v.iter_mut().enumerate() {
                *v = [vx[p], vy[p]];
            }
            for (k, p) in grip_particles(t.axis, l.nx, l.ny).into_iter().enumerate() {
                start[i * stride + k] = u[i * n + p][t.axis];
            }
            let along: Vec<f32> = f[i * n..(i + 1) * n].iter().map(|x| x[t.axis]).collect();
            h.start_pull = Some(starting_pull(t, l, &along));
        }
        start
    }

    /// One observation of every replica at `step` (its work added) from its counters and
    /// energy partials; an error if any went non-finite.
    pub fn observation(
        &mut self,
        step: u32,
        counts: &[u32],
        partials: &[[f32; 4]],
    ) -> Result<Vec<Observation>> {
        if let Some(n) = self.discs.as_ref().and_then(|d| d.through) {
            return Err(through_error(n));
        }
        let g = self.energy_groups;
        let per = COUNTS_PER_REPLICA as usize;
        let mut out = Vec::with_capacity(self.replicas.len());
        for (i, h) in self.replicas.iter().enumerate() {
            let (mut v2, mut u2, mut pot) = (0f64, 0f64, 0f64);
            for p in &partials[i * g..(i + 1) * g] {
                v2 += p[0] as f64;
                u2 += p[1] as f64;
                pot += p[2] as f64;
            }
            let kinetic = 0.5 * h.mass * v2;
            if !kinetic.is_finite() || !u2.is_finite() || !pot.is_finite() {
                return Err(Error::NonFinite {
                    step,
                    last_finite: self.last_finite_step,
                });
            }
            let tension = h.stages.of_step(step).1.tension.as_ref();
            let disc = self.discs.as_ref().and_then(|d| d.observed(i));
            let (disc_k, disc_e) = disc.map_or((0.0, 0.0), |d| (d.0, d.1));
            out.push(Observation {
                step,
                broken: BrokenCounts::from_counters(&counts[i * per..(i + 1) * per]),
                kinetic: kinetic + disc_k,
                potential: disc_e + pot,
                external_work: h.external_work,
                stress: tension.map_or(0.0, |t| h.pull / (2.0 * t.area)),
                projectile: disc.map(|d| d.2),
                sphere: None,
            });
        }
        self.last_finite_step = step;
        Ok(out)
    }
}

/// The states of every replica from the packed `u` and `v` buffers (`n` particles per
/// replica), widened to f64.
pub fn states(u: &[[f32; 2]], v: &[[f32; 2]], n: usize) -> Vec<State> {
    u.chunks(n)
        .zip(v.chunks(n))
        .map(|(u, v)| State {
            ux: u.iter().map(|x| x[0] as f64).collect(),
            uy: u.iter().map(|x| x[1] as f64).collect(),
            vx: v.iter().map(|x| x[0] as f64).collect(),
            vy: v.iter().map(|x| x[1] as f64).collect(),
        })
        .collect()
}
