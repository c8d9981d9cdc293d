//! The fused step's state as the GPU engine's FCC kernels hold it (the same layout), so
//! the GPU engine keeps a fused engine as its host mirror: it uploads the mirror's arrays
//! at the start and loads the device's back into it to observe, so observations, break
//! states and fields come from the same code on both engines.

use super::layout::Consts;
use super::{count, FccFused};
use crate::engine::{INTACT, PREBROKEN};
use crate::lattice::NO_BOND;
use crate::model::BrokenCounts;
use crate::real::Real;
use crate::sample_fcc::FccSample;

/// The arrays of a fused engine in its layout (see [`super::layout::Shape`]).
pub(crate) struct DeviceState<T> {
    /// Displacements at the current step.
    pub(crate) u: Vec<T>,
    pub(crate) v: Vec<T>,
    pub(crate) f: Vec<T>,
    /// The bonds' limits.
    pub(crate) limit: Vec<T>,
    /// The break state of the bond at each limit ([`INTACT`] where none).
    pub(crate) state_at: Vec<u32>,
    /// The step and the external work done so far.
    pub(crate) step: u32,
    pub(crate) external_work: f64,
}

impl<'s, T: Real> FccFused<'s, T> {
    /// The sample it runs.
    pub(crate) fn sample(&self) -> &'s FccSample {
        self.sample
    }

    /// Its constants and layout.
    pub(crate) fn consts(&self) -> &Consts<T> {
        &self.c
    }

    /// Its arrays, with the break states at the limits.
    pub(crate) fn device_state(&self) -> DeviceState<T> {
        let mut state_at = vec![INTACT; self.limit.len()];
        for (at, &b) in self.bond_at.iter().enumerate() {
            if b != NO_BOND {
                state_at[at] = self.state[b as usize];
            }
        }
        DeviceState {
            u: self.u.clone(),
            v: self.v.clone(),
            f: self.f.clone(),
            limit: self.limit.clone(),
            state_at,
            step: self.step,
            external_work: self.external_work,
        }
    }

    /// Takes `d` as its state: the arrays, the bonds' break states (in bond order), and
    /// the broken counts recounted from them.
    pub(crate) fn load_device_state(&mut self, d: DeviceState<T>) {
        let s = self.sample;
        let mut broken = BrokenCounts::default();
        for (at, &b) in self.bond_at.iter().enumerate() {
            if b == NO_BOND {
                continue;
            }
            let st = d.state_at[at];
            self.state[b as usize] = st;
            if st != INTACT && st != PREBROKEN {
                let kind = s.classes[s.bond_class[b as usize] as usize].kind;
                count(
                    &mut broken,
                    kind,
                    self.orientation[(at / self.c.shape.w) % 6],
                );
            }
        }
        self.broken = broken;
        (self.u, self.v, self.f, self.limit) = (d.u, d.v, d.f, d.limit);
        // The device indexes across the seam; the host's pass reads the ghost columns.
        self.mirror(super::Mirrored::U);
        self.mirror(super::Mirrored::Limits);
        self.step = d.step;
        self.external_work = d.external_work;
    }
}
