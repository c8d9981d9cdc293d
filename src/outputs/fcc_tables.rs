//! The files of an FCC run that the 2D runs also write, in the same formats:
//! `bonds.csv` (with the orientation `layer` for the bonds between layers),
//! `fragments.csv` and `fragments.png`, and a tension test's `stress_strain.png`.

use std::path::Path;

use crate::engine::Observation;
use crate::error::Result;
use crate::observers::fragments::fcc_fragments;
use crate::outputs::bonds_table::{write_bond_rows, BondRow, BondRows};
use crate::outputs::files::{
    fragments_csv, fragments_plot, stress_strain_line, stress_strain_picture, write_atomic,
    write_atomic_with,
};
use crate::sample_fcc::FccSample;

/// `bonds.csv` of an FCC run, streamed to `out`: the 2D columns (`bond`, `p`, `q`,
/// `orientation`, `class`, `prebroken`, `break_step`), every bond or (`every` false) the
/// broken ones only. `p < q` are 0-based site indices; `orientation` is `0`, `p60` or
/// `m60` within a layer, `layer` between layers.
pub fn write_bonds_csv(
    out: &mut dyn std::io::Write,
    s: &FccSample,
    break_steps: &[u32],
    every: bool,
) -> std::io::Result<()> {
    let l = &s.lattice;
    write_bond_rows(out, break_steps, every, |b| BondRow {
        ends: l.bonds[b],
        orientation: l.orientation_label(b),
        class: &s.classes[s.bond_class[b] as usize].name,
        prebroken: s.prebroken[b],
    })
}

/// The stress-strain lines of the tension stages of a run of `s` (none without one).
fn stress_strain_lines(s: &FccSample, obs: &[Observation]) -> Vec<crate::outputs::plots::Line> {
    s.stages
        .iter()
        .filter_map(|st| {
            let t = st.tension.as_ref()?;
            let points = obs
                .iter()
                .filter(|o| o.step >= st.first && o.step <= st.last())
                .map(|o| (t.strain((o.step - st.first) as f64 * s.dt), o.stress))
                .collect();
            Some(stress_strain_line(&st.name, t.rate, points))
        })
        .collect()
}

/// Writes `bonds.csv` (rows as `rows` asks), `fragments.csv`, `fragments.png` and, with a
/// tension test, `stress_strain.png` of a finished run of `s` into `dir`.
pub fn write_tables(
    dir: &Path,
    s: &FccSample,
    obs: &[Observation],
    break_steps: &[u32],
    rows: BondRows,
) -> Result<()> {
    let every = rows.every_of(s.lattice.n_bonds());
    write_atomic_with(&dir.join("bonds.csv"), |w| {
        write_bonds_csv(w, s, break_steps, every)
    })?;
    let frags = fcc_fragments(&s.lattice, break_steps);
    write_atomic(&dir.join("fragments.csv"), fragments_csv(&frags).as_bytes())?;
    fragments_plot(&frags)?.write(&dir.join("fragments.png"))?;
    if let Some(plot) = stress_strain_picture(&stress_strain_lines(s, obs))? {
        plot.write(&dir.join("stress_strain.png"))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bonds_csv_lists_every_bond_or_the_broken_ones_with_their_layer_label() {
        let mut c = crate::RunConfig::default();
        c.lattice.kind = crate::config::LatticeKind::Fcc;
        (c.lattice.nx, c.lattice.ny, c.lattice.nz) = (6, 6, 3);
        c.microstructure.microcracks.fraction = Some(0.1);
        let s = FccSample::build(&c).unwrap();
        let states = crate::model::breaks::initial_states(&s.prebroken);
        let table = |every| {
            let mut out = Vec::new();
            write_bonds_csv(&mut out, &s, &states, every).unwrap();
            String::from_utf8(out).unwrap()
        };
        let all = table(true);
        assert_eq!(all.lines().count() - 1, s.lattice.n_bonds());
        let broken = table(false);
        let n_pre = s.prebroken.iter().filter(|&&b| b).count();
        assert!(n_pre > 0);
        assert_eq!(broken.lines().count() - 1, n_pre);
        assert!(broken.lines().skip(1).all(|r| r.contains(",1,")));
        // Each label names the bond's direction: `layer` exactly where the ends' layers
        // differ.
        for row in all.lines().skip(1) {
            let f: Vec<&str> = row.split(',').collect();
            let (p, q): (usize, usize) = (f[1].parse().unwrap(), f[2].parse().unwrap());
            let between = s.lattice.ijk(p)[2] != s.lattice.ijk(q)[2];
            assert_eq!(f[3] == "layer", between, "{row}");
        }
    }
}
