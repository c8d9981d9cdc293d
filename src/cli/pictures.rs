//! Picture and export options shared by `brittle run` and `brittle study`.

use clap::Args;

use crate::error::Result;
use crate::outputs::extras::Extras;
use crate::sample::Sample;

/// Crack-map frames, field pictures, animation and exports.
#[derive(Args, Debug, Clone)]
pub struct PictureArgs {
    /// Steps for crack-map frames (and field pictures and exports), e.g. 250,500,1000,2500,5000.
    #[arg(long, value_delimiter = ',')]
    frames: Vec<u32>,
    /// Field pictures at each frame: speed, energy, sxx, syy, sxy.
    #[arg(long, value_delimiter = ',')]
    fields: Vec<String>,
    /// Displacement magnification of the field pictures.
    #[arg(long, default_value_t = 50.0)]
    magnify: f64,
    /// Exports at each frame: xyz (extended XYZ, OVITO), dump (LAMMPS text dump), vtk (ParaView).
    #[arg(long, value_delimiter = ',')]
    export: Vec<String>,
    /// Also write crack.gif, an animation of crack growth.
    #[arg(long)]
    gif: bool,
    /// Colour frames and the GIF by bond class or by break step (with a colour bar).
    #[arg(long, default_value = "class")]
    color_by: String,
}

impl PictureArgs {
    /// The checked outputs for `sample`.
    pub fn extras(&self, sample: &Sample) -> Result<Extras> {
        let mut e = Extras {
            frames: self.frames.clone(),
            fields: self
                .fields
                .iter()
                .map(|f| f.parse())
                .collect::<Result<_>>()?,
            magnify: self.magnify,
            exports: self
                .export
                .iter()
                .map(|f| f.parse())
                .collect::<Result<_>>()?,
            gif: self.gif,
            color_by: self.color_by.parse()?,
        };
        e.check(sample)?;
        Ok(e)
    }
}
