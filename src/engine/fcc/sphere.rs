//! A sphere striking the block on the FCC CPU steps ([`crate::model::fcc_projectile`]):
//! its half kicks and drift in f64, and its contact forces on the particles within reach
//! at their drifted positions, which the step adds to theirs (fixed particles take none).

use rayon::prelude::*;

use super::drive::Field3;
use super::CHUNK;
use crate::model::fcc_projectile::{Flight, Sphere};
use crate::real::Real;
use crate::sample_fcc::FccSample;

/// A particle's contact: the force on it, N, the energy, J, and whether it went through.
type Touch = ([f64; 3], f64, bool);

/// The sphere of a run, in flight.
pub(super) struct Strike {
    sphere: Sphere,
    pub(super) flight: Flight,
    /// The first step at which a particle went past the contact's floor.
    pub(super) through: Option<u32>,
    /// The particles it may touch (present, not fixed) and their sites, m.
    free: Vec<(usize, [f64; 3])>,
    /// The period along x where the rows wrap, m: a particle is then seen at its nearest
    /// image.
    period_x: Option<f64>,
}

impl Strike {
    /// The strike of `s`'s first stage, if it has a projectile (at its start, the block
    /// at rest).
    pub(super) fn of(s: &FccSample) -> Option<Self> {
        let sphere = s.stages[0].projectile.clone()?;
        Some(Self::with_flight(s, Flight::start(&sphere), sphere))
    }

    fn with_flight(s: &FccSample, flight: Flight, sphere: Sphere) -> Self {
        let l = &s.lattice;
        let free = (0..l.n_particles())
            .filter(|&p| l.is_present(p) && !s.is_held(p))
            .map(|p| (p, l.site(p)))
            .collect();
        Strike {
            flight,
            sphere,
            through: None,
            free,
            period_x: l.periodic_x.then(|| l.period_x()),
        }
    }

    /// Its kinetic energy at the start, J: work done on the block.
    pub(super) fn initial_work(&self) -> f64 {
        self.sphere.kinetic(self.sphere.velocity)
    }

    /// The first half kick and drift of a step of `dt`.
    pub(super) fn drift(&mut self, dt: f64) {
        self.flight.drift(&self.sphere, dt);
    }

    /// The contact forces at displacements `u`, in particle order, as the particles get
    /// them (to add to their bond forces); the sphere's force is minus their sum, its
    /// contact energy theirs. `next` is the step being made (for a particle that goes
    /// through).
    pub(super) fn touch<T: Real, F: Field3<T> + Sync + ?Sized>(
        &mut self,
        u: &F,
        next: u32,
    ) -> Vec<(usize, [T; 3])> {
        // The particles within reach, found on the engine's threads in chunks of the
        // particle order, then added up in that order (the same sums on any threads).
        let hits: Vec<Vec<_>> = self
            .free
            .par_chunks(CHUNK)
            .map(|chunk| {
                chunk
                    .iter()
                    .filter_map(|&(p, site)| self.hit(p, site, u.get3(p)))
                    .collect()
            })
            .collect();
        self.gather(hits.into_iter().flatten(), next)
    }

    /// [`Strike::touch`] where `listed` (ascending particles, each with its displacement)
    /// holds every particle within reach: the same forces, from these alone.
    pub(super) fn touch_listed<T: Real>(
        &mut self,
        listed: &[(usize, [T; 3])],
        next: u32,
    ) -> Vec<(usize, [T; 3])> {
        let free = &self.free;
        let hits: Vec<_> = listed
            .iter()
            .filter_map(|&(p, up)| {
                let at = free.binary_search_by_key(&p, |f| f.0).ok()?;
                self.hit(p, free[at].1, up)
            })
            .collect();
        self.gather(hits.into_iter(), next)
    }

    /// The centre and the half-width of the box a particle must be in to touch (each
    /// coordinate within it of the centre's; along x at the nearest image where the rows
    /// wrap), m.
    pub(super) fn reach_box(&self) -> ([f64; 3], f64) {
        (self.flight.x, self.sphere.radius + self.sphere.reach)
    }

    /// Particle `p`'s contact (force, energy, whether it went through) at site `site`
    /// and displacement `up`, if it is within reach.
    fn hit<T: Real>(&self, p: usize, site: [f64; 3], up: [T; 3]) -> Option<(usize, Touch)> {
        let (c, reach) = self.reach_box();
        let mut x: [f64; 3] = std::array::from_fn(|k| site[k] + up[k].to_f64());
        if let Some(l) = self.period_x {
            x[0] -= l * ((x[0] - c[0]) / l).round();
        }
        if (0..3).any(|k| (x[k] - c[k]).abs() >= reach) {
            return None;
        }
        Some((p, self.sphere.contact(x, c)))
    }

    /// The contact forces of `hits` (in particle order) as the particles get them, their
    /// sum's negative and their energy the sphere's.
    fn gather<T: Real>(
        &mut self,
        hits: impl Iterator<Item = (usize, Touch)>,
        next: u32,
    ) -> Vec<(usize, [T; 3])> {
        let (mut force, mut energy) = ([0.0; 3], 0.0);
        let mut out = Vec::new();
        for (p, (fc, e, through)) in hits {
            if through && self.through.is_none() {
                self.through = Some(next);
            }
            if e > 0.0 || fc != [0.0; 3] {
                let fp = fc.map(T::from_f64);
                for k in 0..3 {
                    force[k] -= fp[k].to_f64();
                }
                out.push((p, fp));
                energy += e;
            }
        }
        self.flight.f = force;
        self.flight.energy = energy;
        out
    }

    /// The second half kick of a step of `dt`.
    pub(super) fn kick(&mut self, dt: f64) {
        self.flight.kick(&self.sphere, dt);
    }

    /// Its kinetic and contact energy now, J.
    pub(super) fn energies(&self) -> (f64, f64) {
        (self.sphere.kinetic(self.flight.v), self.flight.energy)
    }
}

/// At the start of stage `k` of `s` (a stage after the first): the last stage's sphere is
/// taken away with its kinetic and contact energy, and stage `k`'s comes in with its
/// kinetic energy (both as work, so `K + V - W` stays), backed off until it is out of
/// reach of the block at displacements `u` ([`Flight::arrive`]). Returns the change of
/// the external work, J.
pub(super) fn restage<T: Real, F: Field3<T> + ?Sized>(
    strike: &mut Option<Strike>,
    s: &FccSample,
    k: usize,
    u: &F,
) -> f64 {
    let mut work = 0.0;
    if let Some(old) = strike.take() {
        let (kinetic, contact) = old.energies();
        work -= kinetic + contact;
    }
    if let Some(sphere) = &s.stages[k].projectile {
        let l = &s.lattice;
        let xs = (0..l.n_particles()).filter(|&p| l.is_present(p)).map(|p| {
            let (site, up) = (l.site(p), u.get3(p));
            std::array::from_fn(|c| site[c] + up[c].to_f64())
        });
        let period = l.periodic_x.then(|| l.period_x());
        let flight = Flight::arrive(sphere, xs, period);
        work += sphere.kinetic(sphere.velocity);
        *strike = Some(Strike::with_flight(s, flight, sphere.clone()));
    }
    work
}
