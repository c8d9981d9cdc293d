//! Picture and export options shared by `brittle run` and `brittle study`.

use clap::Args;

use crate::error::{Error, Result};
use crate::outputs::bonds_table::BondRows;
use crate::outputs::crackmap::ColorBy;
use crate::outputs::export::Format;
use crate::outputs::extras::Extras;
use crate::outputs::fields::Field;

/// Parses one option value with the output type's own parser, so that clap refuses a bad
/// value (exit 2, naming the option) before anything runs.
fn parse<T: std::str::FromStr<Err = Error>>(s: &str) -> std::result::Result<T, String> {
    s.parse::<T>().map_err(|e| match e {
        Error::Config { msg, .. } => msg,
        e => e.to_string(),
    })
}

/// Crack-map frames, field pictures, animation and exports.
#[derive(Args, Debug, Clone)]
pub struct PictureArgs {
    /// Steps for crack-map frames (and field pictures and exports), e.g. 250,500,1000,2500,5000.
    #[arg(long, value_delimiter = ',')]
    frames: Vec<u32>,
    /// Field pictures at each frame: speed, energy, sxx, syy, sxy (on fcc also szz, sxz,
    /// syz, drawn in sections).
    #[arg(long, value_delimiter = ',', value_parser = parse::<Field>)]
    fields: Vec<Field>,
    /// Displacement magnification of the field pictures [default: 50].
    #[arg(long, allow_negative_numbers = true)]
    magnify: Option<f64>,
    /// Exports at each frame: xyz (extended XYZ: OVITO, ASE), dump (LAMMPS text dump), data (LAMMPS data file per frame), vtk (VTK XML .vtu per frame and run.pvd: ParaView, VTK, meshio; alias vtu).
    #[arg(long, value_delimiter = ',', value_parser = parse::<Format>)]
    export: Vec<Format>,
    /// Also write crack.gif, an animation of crack growth.
    #[arg(long)]
    gif: bool,
    /// Colour frames and the GIF by bond class or by break step (with a colour bar) [default: class].
    #[arg(long, value_parser = parse::<ColorBy>)]
    color_by: Option<ColorBy>,
    /// Bonds listed in bonds.csv: auto (every bond up to 1,000,000 bonds, the broken ones
    /// above), all, or broken [default: auto].
    #[arg(long, value_parser = parse::<BondRows>)]
    bonds: Option<BondRows>,
}

impl PictureArgs {
    /// The checked outputs for a run of `steps` steps; a value given twice counts once.
    pub fn extras(&self, steps: u32) -> Result<Extras> {
        let mut e = Extras {
            frames: self.frames.clone(),
            fields: dedup(&self.fields),
            magnify: self.magnify.unwrap_or(50.0),
            exports: dedup(&self.export),
            gif: self.gif,
            color_by: self.color_by.unwrap_or_default(),
            bonds: self.bonds.unwrap_or_default(),
        };
        e.check(steps)?;
        Ok(e)
    }

    /// The first option given that an fcc run's pictures do not take: `--color-by` (they
    /// are coloured by depth) and `--magnify` (they are drawn at the sites).
    pub fn not_on_fcc(&self) -> Option<&'static str> {
        [
            (self.color_by.is_some(), "--color-by"),
            (self.magnify.is_some(), "--magnify"),
        ]
        .into_iter()
        .find_map(|(given, name)| given.then_some(name))
    }

    /// The first picture option given, if any (for commands where they do nothing).
    pub fn first_given(&self) -> Option<&'static str> {
        [
            (!self.frames.is_empty(), "--frames"),
            (!self.fields.is_empty(), "--fields"),
            (self.magnify.is_some(), "--magnify"),
            (!self.export.is_empty(), "--export"),
            (self.gif, "--gif"),
            (self.color_by.is_some(), "--color-by"),
            (self.bonds.is_some(), "--bonds"),
        ]
        .into_iter()
        .find_map(|(given, name)| given.then_some(name))
    }
}

/// `v` without repeats, in first-seen order.
fn dedup<T: PartialEq + Clone>(v: &[T]) -> Vec<T> {
    let mut out: Vec<T> = Vec::with_capacity(v.len());
    for x in v {
        if !out.contains(x) {
            out.push(x.clone());
        }
    }
    out
}
