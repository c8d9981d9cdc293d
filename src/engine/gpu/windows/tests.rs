//! Unit tests of the windows' plan.

use super::*;
use crate::lattice::Lattice;

fn plan_of(l: &Lattice, contact: bool, binding: u64, max_groups: u32) -> Plan {
    let bonds: Vec<u32> = (l.bonds.iter())
        .map(|b| super::super::layout::bond_entry(b.p, b.orientation as u32))
        .collect();
    let s = Sizes {
        n: l.n_particles() as u32,
        nb: l.n_bonds() as u32,
        nx: l.nx as u32,
        replicas: 1,
        contact,
    };
    let lim = Bounds {
        binding,
        align: 256,
        max_groups,
    };
    Plan::new(s, &bonds, lim).unwrap()
}

#[test]
fn a_batch_that_fits_one_binding_has_one_window_over_everything() {
    let l = Lattice::new(30, 31, 1e-6).unwrap();
    let p = plan_of(&l, true, 1 << 20, 8);
    assert_eq!(p.particles.len(), 1);
    assert_eq!(p.particles, p.bonds);
    let u = p.particles[0].uniform;
    assert_eq!((u.p_base, u.p_begin, u.p_end), (0, 0, 930));
    assert_eq!((u.b_base, u.b_begin, u.b_end), (0, 0, l.n_bonds() as u32));
    assert_eq!(p.particles[0].range(Binding::U), None);
    assert_eq!(p.break_list, l.n_bonds() as u64);
}

const BINDING: u64 = 64 << 10;

/// Windowed plans of a 100 x 101 lattice, with free and periodic rows.
fn windowed() -> Vec<(Lattice, Plan)> {
    [false, true]
        .into_iter()
        .map(|periodic| {
            let l = Lattice::with_shape(100, 101, 1e-6, None, periodic).unwrap();
            let p = plan_of(&l, true, BINDING, 8);
            assert!(p.particles.len() > 2 && p.bonds.len() > 2, "{periodic}");
            assert_eq!(p.break_list, BINDING / 4);
            (l, p)
        })
        .collect()
}

/// Checks that `w`'s ranges fit a binding and start aligned, and returns its bound
/// particles.
fn bound_particles(w: &Window) -> Range<u64> {
    for b in Binding::ALL {
        if let Some(r) = w.range(b) {
            assert!(r.end - r.start <= BINDING, "{b:?}");
            assert_eq!(r.start % 256, 0, "{b:?}");
        }
    }
    let [parts, _, g] = w.bound.clone().unwrap();
    let u = w.uniform;
    assert_eq!(parts.start, u.p_base as u64);
    assert_eq!(g.start, u.g_base as u64);
    assert!(g.start <= u.g_begin as u64 && u.g_end as u64 <= g.end);
    parts
}

#[test]
fn particle_windows_step_every_particle_once_with_its_bonds_far_ends_bound() {
    for (l, p) in windowed() {
        let mut next = 0;
        for w in &p.particles {
            let u = w.uniform;
            assert_eq!((u.p_begin, u.p_begin % ENERGY_CHUNK), (next, 0));
            next = u.p_end;
            let parts = bound_particles(w);
            // Both ends of every bond of a particle stepped are bound (the gather
            // reads the far ends of its bonds).
            let own = u.p_begin..u.p_end;
            for b in &l.bonds {
                if own.contains(&b.p) || own.contains(&b.q) {
                    assert!(parts.contains(&(b.p as u64)) && parts.contains(&(b.q as u64)));
                }
            }
            assert!(u.stride / WORKGROUP <= 8);
            let [x, z] = w.particle_dispatch();
            assert!(x * z * WORKGROUP >= u.p_end - u.p_begin && z <= 8);
            assert!(w.energy_dispatch() <= 8);
        }
        assert_eq!(next, l.n_particles() as u32);
    }
}

#[test]
fn bond_windows_own_every_bond_once_with_both_its_ends_bound() {
    for (l, p) in windowed() {
        let mut next = 0;
        for w in &p.bonds {
            let u = w.uniform;
            assert_eq!((u.b_begin, u.b_begin % ENERGY_CHUNK), (next, 0));
            next = u.b_end;
            let parts = bound_particles(w);
            let [_, bs, _] = w.bound.clone().unwrap();
            assert!(bs.start <= u.b_begin as u64 && u.b_end as u64 <= bs.end);
            assert!(w.energy_dispatch() <= 8);
            for b in &l.bonds[u.b_begin as usize..u.b_end as usize] {
                assert!(parts.contains(&(b.p as u64)) && parts.contains(&(b.q as u64)));
            }
        }
        assert_eq!(next, l.n_bonds() as u32);
    }
}

#[test]
fn windows_are_sized_to_the_device_s_dispatch() {
    // One workgroup a dimension: windows of 64 particles, 4096 bonds at most.
    let l = Lattice::new(40, 41, 1e-6).unwrap();
    let p = plan_of(&l, false, 16 << 10, 1);
    for w in &p.particles {
        assert_eq!(w.particle_dispatch(), [1, 1]);
        assert_eq!(w.energy_dispatch(), 1);
    }
    assert_eq!(p.particles.len(), l.n_particles().div_ceil(64));
    assert!(p.bonds.iter().all(|w| w.energy_dispatch() == 1));
}

#[test]
fn a_row_longer_than_a_binding_is_refused_naming_the_limit() {
    let l = Lattice::new(3000, 4, 1e-6).unwrap();
    let bonds: Vec<u32> = vec![0; l.n_bonds()];
    let s = Sizes {
        n: l.n_particles() as u32,
        nb: l.n_bonds() as u32,
        nx: 3000,
        replicas: 1,
        contact: false,
    };
    let lim = Bounds {
        binding: 64 << 10,
        align: 256,
        max_groups: 65535,
    };
    let e = Plan::new(s, &bonds, lim).unwrap_err();
    assert!(
        e.to_string().contains("max_storage_buffer_binding_size"),
        "{e}"
    );
}
