//! What drives the FCC reference step besides the pulse (MODEL.md section 8 on the FCC
//! lattice), stage by stage: the grips of a tension test along z ([`FccTension`]), viscous
//! damping relative to its affine field (to rest without one), and the start of a
//! tension stage after the first (the centre-of-mass velocity removed, the affine field
//! added, the grips from where the block is).

use crate::model::fcc_tension::FccTension;
use crate::real::Real;
use crate::sample_fcc::FccSample;

/// One stage's drive.
struct StageDrive<T> {
    first: u32,
    last: u32,
    tension: Option<FccTension>,
    /// `damping dt`, and the affine z velocity of each layer (0 without tension).
    c: T,
    affine: Vec<T>,
}

/// The grips and damping of a run's stages, and the grips' pull and power at the last
/// step.
pub(super) struct Drive<T> {
    stages: Vec<StageDrive<T>>,
    current: usize,
    /// Grip particles and their grip (0 low, 1 high): layer 0 ascending, then the last.
    grips: Vec<(usize, usize)>,
    /// The grips' z displacement where the current tension stage started (none: from
    /// rest, the first stage).
    u0: Option<Vec<T>>,
    layer: usize,
    mass: f64,
    /// The grips' outward pull (both added), N, and their power, W.
    pull: f64,
    power: f64,
}

impl<T: Real> Drive<T> {
    /// The drive of `s`: `None` with one stage and neither tension nor damping.
    pub(super) fn of(s: &FccSample) -> Option<Self> {
        if !s.staged && !s.any_tension() && !s.any_damping() {
            return None;
        }
        let l = &s.lattice;
        let layer = l.nx * l.ny;
        let stages = s
            .stages
            .iter()
            .map(|st| StageDrive {
                first: st.first,
                last: st.last(),
                tension: st.tension.clone(),
                c: T::from_f64(st.damping * s.dt),
                affine: (0..l.nz)
                    .map(|k| {
                        let z = k as f64 * l.layer_spacing();
                        T::from_f64(st.tension.as_ref().map_or(0.0, |t| t.affine_velocity(z)))
                    })
                    .collect(),
            })
            .collect();
        Some(Drive {
            stages,
            current: 0,
            grips: (0..layer)
                .map(|p| (p, 0))
                .chain((0..layer).map(|p| ((l.nz - 1) * layer + p, 1)))
                .collect(),
            u0: None,
            layer,
            mass: s.material.mass,
            pull: 0.0,
            power: 0.0,
        })
    }

    fn stage(&self) -> &StageDrive<T> {
        &self.stages[self.current]
    }

    /// The velocities a run starts from: the affine field of its first stage's tension.
    pub(super) fn start(&self, v: &mut [[T; 3]]) {
        if self.stage().tension.is_none() {
            return;
        }
        for (p, v) in v.iter_mut().enumerate() {
            v[2] = self.stage().affine[p / self.layer];
        }
    }

    /// Before making step `next`: where a new stage with a tension test starts, the
    /// centre-of-mass velocity is removed and the affine field added (in f64, rounded
    /// once) and the grips start from where they are. Returns the change of kinetic
    /// energy, work done on the block.
    pub(super) fn begin_step(&mut self, next: u32, u: &[[T; 3]], v: &mut [[T; 3]]) -> f64 {
        let k = stage_of_drive(&self.stages, next);
        if k == self.current {
            return 0.0;
        }
        self.current = k;
        let Some(t) = self.stages[k].tension.clone() else {
            return 0.0;
        };
        let kinetic = |v: &[[T; 3]]| -> f64 {
            0.5 * self.mass
                * v.iter()
                    .map(|v| v.iter().map(|c| c.to_f64() * c.to_f64()).sum::<f64>())
                    .sum::<f64>()
        };
        let before = kinetic(v);
        let n = v.len() as f64;
        let mean: [f64; 3] =
            std::array::from_fn(|c| v.iter().map(|v| v[c].to_f64()).sum::<f64>() / n);
        for (p, v) in v.iter_mut().enumerate() {
            let aff = self.stages[k].affine[p / self.layer].to_f64();
            for c in 0..3 {
                let a = if c == 2 { aff } else { 0.0 };
                v[c] = T::from_f64(v[c].to_f64() - mean[c] + a);
            }
        }
        for &(p, g) in &self.grips {
            v[p][2] = T::from_f64(t.grip_v[g]);
        }
        self.u0 = Some(self.grips.iter().map(|&(p, _)| u[p][2]).collect());
        kinetic(v) - before
    }

    /// After the drift to step `next` (time step `dt`): the grips of a tension stage
    /// where they are prescribed, moving at their velocity.
    pub(super) fn hold(&self, next: u32, dt: f64, u: &mut [[T; 3]], v: &mut [[T; 3]]) {
        let st = self.stage();
        let Some(t) = &st.tension else { return };
        let tau = (next - st.first) as f64 * dt;
        for (i, &(p, g)) in self.grips.iter().enumerate() {
            let du = T::from_f64(t.grip_v[g] * tau);
            u[p][2] = match &self.u0 {
                None => du,
                Some(u0) => u0[i] + du,
            };
            v[p][2] = T::from_f64(t.grip_v[g]);
        }
    }

    /// From the step's forces: the grips' pull and power (in a tension stage); returns
    /// the work they did over the step (trapezoidal in the power), J.
    pub(super) fn pull(&mut self, f: &[[T; 3]], dt: f64) -> f64 {
        let Some(t) = &self.stage().tension else {
            self.pull = 0.0;
            return 0.0;
        };
        let (mut pull, mut power) = (0.0, 0.0);
        for &(p, g) in &self.grips {
            // The grip's force on the particle: minus the bonds'.
            let force = -f[p][2].to_f64();
            pull += if g == 0 { -force } else { force };
            power += force * t.grip_v[g];
        }
        let work = 0.5 * (self.power + power) * dt;
        (self.pull, self.power) = (pull, power);
        work
    }

    /// After the closing half kick: damping relative to the affine field, then the grips
    /// of a tension stage at their velocity.
    pub(super) fn damp(&self, v: &mut [[T; 3]]) {
        let st = self.stage();
        let c = st.c;
        if c != T::ZERO {
            for (p, v) in v.iter_mut().enumerate() {
                let a = st.affine[p / self.layer];
                v[0] -= c * v[0];
                v[1] -= c * v[1];
                v[2] -= c * (v[2] - a);
            }
        }
        if let Some(t) = &st.tension {
            for &(p, g) in &self.grips {
                v[p][2] = T::from_f64(t.grip_v[g]);
            }
        }
    }

    /// The stress of the current stage's tension test, Pa (0 without one).
    pub(super) fn stress(&self) -> f64 {
        self.stage()
            .tension
            .as_ref()
            .map_or(0.0, |t| self.pull / (2.0 * t.area))
    }
}

/// The stage that makes step `n` ([`crate::model::fcc_stages::stage_of`]'s rule).
fn stage_of_drive<T>(stages: &[StageDrive<T>], n: u32) -> usize {
    stages
        .iter()
        .position(|s| n <= s.last)
        .unwrap_or(stages.len() - 1)
}
