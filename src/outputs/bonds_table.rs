//! `bonds.csv`, the per-bond table of a run on either lattice: which bonds it lists
//! ([`BondRows`]), and its rows ([`write_bond_rows`]; [`write_bonds_csv`] for the
//! triangle, [`crate::outputs::fcc_tables`] for fcc).

use crate::engine::{INTACT, PREBROKEN};
use crate::error::{Error, Result};
use crate::outputs::files::csv_writer;
use crate::sample::Sample;

pub use crate::resources::BONDS_CSV_ALL_UP_TO;

/// Which bonds `bonds.csv` lists.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BondRows {
    /// Every bond up to [`BONDS_CSV_ALL_UP_TO`] bonds, the broken ones above.
    #[default]
    Auto,
    /// Every bond.
    All,
    /// Bonds broken before or during the run.
    Broken,
}

impl std::str::FromStr for BondRows {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(BondRows::Auto),
            "all" => Ok(BondRows::All),
            "broken" => Ok(BondRows::Broken),
            _ => Err(Error::config(
                "--bonds",
                format!("must be auto, all or broken, got {s:?}"),
            )),
        }
    }
}

impl BondRows {
    /// Whether every bond is listed for `sample`.
    pub fn every_bond(self, sample: &Sample) -> bool {
        self.every_of(sample.lattice.n_bonds())
    }

    /// Whether every bond is listed for a sample of `n_bonds` bonds.
    pub fn every_of(self, n_bonds: usize) -> bool {
        match self {
            BondRows::Auto => n_bonds <= BONDS_CSV_ALL_UP_TO,
            BondRows::All => true,
            BondRows::Broken => false,
        }
    }
}

/// Per-bond table: ends, orientation, class, pre-broken flag and break step (empty if
/// the bond never broke); every bond, or (`every` false) only the broken ones.
pub fn bonds_csv(sample: &Sample, break_steps: &[u32], every: bool) -> String {
    let mut out = Vec::new();
    write_bonds_csv(&mut out, sample, break_steps, every).expect("writing to memory cannot fail");
    String::from_utf8(out).expect("CSV of UTF-8 cells is UTF-8")
}

/// [`bonds_csv`], streamed to `out`.
pub fn write_bonds_csv(
    out: &mut dyn std::io::Write,
    sample: &Sample,
    break_steps: &[u32],
    every: bool,
) -> std::io::Result<()> {
    let l = &sample.lattice;
    let micro = &sample.microstructure;
    write_bond_rows(out, break_steps, every, |b| {
        let bond = l.bonds[b];
        BondRow {
            ends: [bond.p, bond.q],
            orientation: bond.orientation.label(),
            class: &micro.classes[micro.bond_class[b] as usize].name,
            prebroken: micro.prebroken[b],
        }
    })
}

/// What `bonds.csv` says of one bond besides its index and break state.
pub struct BondRow<'a> {
    /// Its ends `p`, `q` (0-based).
    pub ends: [u32; 2],
    /// Its direction's label.
    pub orientation: &'a str,
    /// Its class's name.
    pub class: &'a str,
    /// Whether it was broken before the run.
    pub prebroken: bool,
}

/// The `bonds.csv` table of bonds whose break states are `break_steps` (both lattices):
/// the header, then bond `b`'s index, [`BondRow`] (`row(b)`) and break step (empty if
/// intact or pre-broken), for every bond or (`every` false) the broken ones only.
pub fn write_bond_rows<'a>(
    out: &mut dyn std::io::Write,
    break_steps: &[u32],
    every: bool,
    row: impl Fn(usize) -> BondRow<'a>,
) -> std::io::Result<()> {
    let mut w = csv_writer(out);
    w.write_record([
        "bond",
        "p",
        "q",
        "orientation",
        "class",
        "prebroken",
        "break_step",
    ])?;
    for (b, &state) in break_steps.iter().enumerate() {
        if !every && state == INTACT {
            continue;
        }
        let step = match state {
            INTACT | PREBROKEN => String::new(),
            n => n.to_string(),
        };
        let r = row(b);
        w.write_record([
            b.to_string().as_str(),
            &r.ends[0].to_string(),
            &r.ends[1].to_string(),
            r.orientation,
            r.class,
            if r.prebroken { "1" } else { "0" },
            &step,
        ])?;
    }
    w.flush()
}
