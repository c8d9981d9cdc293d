//! Field pictures: the deformed configuration, displacements magnified by a stated factor,
//! particles coloured by speed, strain energy or a virial stress component, with a colour
//! bar.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::engine::{Frame, INTACT};
use crate::error::{Error, Result};
use crate::model::bond_law::{bond_energy, strain_measure};
use crate::model::breaks::acts;
use crate::observers::stress::particle_virial;
use crate::outputs::canvas::{
    draw_rgb, draw_svg, encode_png, register_font, sample_chart, tick_decimals, tick_label,
    Picture, SampleFrame, FONT,
};
use crate::sample::Sample;

/// What a field picture colours particles by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// |v|, m/s.
    Speed,
    /// Strain energy per particle (half of each bond's), J.
    Energy,
    /// Virial stress xx, Pa.
    Sxx,
    /// Virial stress yy, Pa.
    Syy,
    /// Virial stress xy, Pa.
    Sxy,
    /// On the fcc lattice: virial stress zz, Pa.
    Szz,
    /// On the fcc lattice: virial stress xz, Pa.
    Sxz,
    /// On the fcc lattice: virial stress yz, Pa.
    Syz,
}

impl std::str::FromStr for Field {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim() {
            "speed" => Ok(Field::Speed),
            "energy" => Ok(Field::Energy),
            "sxx" => Ok(Field::Sxx),
            "syy" => Ok(Field::Syy),
            "sxy" => Ok(Field::Sxy),
            "szz" => Ok(Field::Szz),
            "sxz" => Ok(Field::Sxz),
            "syz" => Ok(Field::Syz),
            o => Err(Error::config(
                "--fields",
                format!("unknown field {o:?}; allowed: speed, energy, sxx, syy, sxy (and on fcc szz, sxz, syz)"),
            )),
        }
    }
}

impl Field {
    /// File-name part.
    pub fn name(self) -> &'static str {
        match self {
            Field::Speed => "speed",
            Field::Energy => "energy",
            Field::Sxx => "sxx",
            Field::Syy => "syy",
            Field::Sxy => "sxy",
            Field::Szz => "szz",
            Field::Sxz => "sxz",
            Field::Syz => "syz",
        }
    }

    /// Whether it is a stress component (signed: drawn on a diverging scale on fcc).
    pub fn is_stress(self) -> bool {
        !matches!(self, Field::Speed | Field::Energy)
    }

    /// Whether only the fcc lattice has it (the components along z).
    pub fn is_3d_only(self) -> bool {
        matches!(self, Field::Szz | Field::Sxz | Field::Syz)
    }

    fn label(self) -> &'static str {
        match self {
            Field::Speed => "speed (m/s)",
            Field::Energy => "strain energy per particle (J)",
            Field::Sxx => "virial stress σxx (GPa)",
            Field::Syy => "virial stress σyy (GPa)",
            Field::Sxy => "virial stress σxy (GPa)",
            Field::Szz => "virial stress σzz (GPa)",
            Field::Sxz => "virial stress σxz (GPa)",
            Field::Syz => "virial stress σyz (GPa)",
        }
    }

    /// The quantity's name and SI unit, and the factor from [`values`] to that unit.
    fn quantity(self) -> (&'static str, &'static str, f64) {
        match self {
            Field::Speed => ("speed", "m/s", 1.0),
            Field::Energy => ("energy", "J", 1.0),
            Field::Sxx => ("σxx", "Pa", 1e9),
            Field::Syy => ("σyy", "Pa", 1e9),
            Field::Sxy => ("σxy", "Pa", 1e9),
            Field::Szz => ("σzz", "Pa", 1e9),
            Field::Sxz => ("σxz", "Pa", 1e9),
            Field::Syz => ("σyz", "Pa", 1e9),
        }
    }
}

/// The colour of a value at `t` (0 to 1) of its scale: viridis, or for a signed field
/// blue (0) through white (0.5) to red (1).
pub fn field_colour(t: f64, diverging: bool) -> RGBColor {
    if diverging {
        let (r, g, b) = if t < 0.5 {
            let s = t / 0.5;
            (40.0 + 215.0 * s, 70.0 + 185.0 * s, 200.0 + 55.0 * s)
        } else {
            let s = (t - 0.5) / 0.5;
            (255.0 - 35.0 * s, 255.0 - 215.0 * s, 255.0 - 215.0 * s)
        };
        RGBColor(r as u8, g as u8, b as u8)
    } else {
        ViridisRGB::get_color(t)
    }
}

/// Refuses, by name, the fields only the fcc lattice draws.
pub fn check_2d(fields: &[Field]) -> Result<()> {
    match fields.iter().find(|f| f.is_3d_only()) {
        Some(f) => Err(Error::config(
            "--fields",
            format!(
                "{} is a stress along z, drawn on the fcc lattice only; the triangle draws speed, energy, sxx, syy, sxy",
                f.name()
            ),
        )),
        None => Ok(()),
    }
}

/// The colour bar's label and the factor from [`values`] to its numbers: an SI prefix
/// that puts the largest magnitude `m` between 1 and 1000 (`speed (m/s)`, `energy (pJ)`,
/// `σyy (MPa)`).
pub fn bar_scale(field: Field, m: f64) -> (String, f64) {
    let (name, unit, to_si) = field.quantity();
    let si = m * to_si;
    let k = if si > 0.0 && si.is_finite() {
        ((si.log10() / 3.0).floor() as i32).clamp(-6, 3)
    } else {
        0
    };
    // Speeds stay in m/s below 1000 m/s (mm/s would read oddly for a wave).
    let k = if unit == "m/s" { k.max(0) } else { k };
    let prefix = ["a", "f", "p", "n", "µ", "m", "", "k", "M", "G"][(k + 6) as usize];
    (
        format!("{name} ({prefix}{unit})"),
        to_si / 10f64.powi(3 * k),
    )
}

/// Per-particle values of `field` at a frame.
pub fn values(sample: &Sample, frame: &Frame, field: Field) -> Vec<f64> {
    let st = &frame.state;
    match field {
        Field::Speed => (0..st.vx.len()).map(|p| st.vx[p].hypot(st.vy[p])).collect(),
        Field::Energy => {
            let l = &sample.lattice;
            let micro = &sample.microstructure;
            let consts: Vec<_> = micro
                .classes
                .iter()
                .map(|c| c.constants::<f64>(l.spacing, sample.breaking))
                .collect();
            let mut e = vec![0.0; l.n_particles()];
            for (b, bond) in l.bonds.iter().enumerate() {
                let c = &consts[micro.bond_class[b] as usize];
                let (p, q) = (bond.p as usize, bond.q as usize);
                let r = l.reference_vector(bond.orientation);
                let eps = strain_measure(
                    r[0],
                    r[1],
                    st.ux[q] - st.ux[p],
                    st.uy[q] - st.uy[p],
                    c.eps0,
                    c.inv_r0sq,
                );
                if acts(frame.break_steps[b] != INTACT, eps) {
                    let half = 0.5 * bond_energy(eps, c.a);
                    e[p] += half;
                    e[q] += half;
                }
            }
            e
        }
        Field::Szz | Field::Sxz | Field::Syz => {
            unreachable!("{} is refused on the triangle by check_2d", field.name())
        }
        Field::Sxx | Field::Syy | Field::Sxy => {
            let k = match field {
                Field::Sxx => 0,
                Field::Syy => 1,
                _ => 2,
            };
            particle_virial(sample, st, &frame.break_steps)
                .iter()
                .map(|s| s[k] * 1e-9)
                .collect()
        }
    }
}

/// Renders a field picture as PNG bytes (see [`render`]).
pub fn render_png(sample: &Sample, frame: &Frame, field: Field, magnify: f64) -> Result<Vec<u8>> {
    Ok(render(sample, frame, field, magnify)?.png)
}

/// The displaced positions of the particles, um, displacements times `magnify`.
pub fn displaced_um(sample: &Sample, frame: &Frame, magnify: f64) -> Vec<(f64, f64)> {
    let l = &sample.lattice;
    let um = 1e6;
    (0..l.n_particles())
        .map(|p| {
            let x = l.site(p);
            (
                (x[0] + magnify * frame.state.ux[p]) * um,
                (x[1] + magnify * frame.state.uy[p]) * um,
            )
        })
        .collect()
}

/// The layout of a field picture: the sample frame widened to hold every displaced
/// particle (with 8 px, a spacing, to spare), 150 px on the right for the colour bar.
pub fn field_frame(sample: &Sample, frame: &Frame, magnify: f64) -> SampleFrame {
    let l = &sample.lattice;
    SampleFrame::new(l, 8.0, 2.0, 150).enclosing(displaced_um(sample, frame, magnify), 8.0)
}

/// Renders a field picture as PNG and SVG. Diverging quantities (stress) use a symmetric
/// blue-white-red scale; others run from the minimum (dark) to the maximum (bright). The
/// colour bar names the quantity and its unit; the plot range holds every displaced
/// particle.
pub fn render(sample: &Sample, frame: &Frame, field: Field, magnify: f64) -> Result<Picture> {
    let listed = sample.lattice.present_list();
    let all = values(sample, frame, field);
    let v: Vec<f64> = listed.iter().map(|&p| all[p]).collect();
    let diverging = matches!(field, Field::Sxx | Field::Syy | Field::Sxy);
    let (lo, hi) = if diverging {
        let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-30);
        (-m, m)
    } else {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, if hi > lo { hi } else { lo + 1e-30 })
    };
    let picture = field_frame(sample, frame, magnify);
    let all = displaced_um(sample, frame, magnify);
    let pos: Vec<(f64, f64)> = listed.iter().map(|&p| all[p]).collect();
    let title = format!(
        "{} at step {} ({:.1} ns), displacements × {magnify}",
        field.label().split(" (").next().unwrap_or(field.label()),
        frame.step,
        frame.step as f64 * sample.dt * 1e9
    );
    let f = FieldPicture {
        field,
        values: &v,
        pos: &pos,
        range: (lo, hi),
        diverging,
        picture,
        title,
    };
    register_font();
    let (w, h) = (picture.w, picture.h);
    let png = encode_png(w, h, draw_rgb(w, h, |root| f.draw(root))?)?;
    let svg = draw_svg(w, h, |root| f.draw(root))?;
    Ok(Picture { png, svg })
}

struct FieldPicture<'a> {
    field: Field,
    values: &'a [f64],
    pos: &'a [(f64, f64)],
    range: (f64, f64),
    diverging: bool,
    picture: SampleFrame,
    title: String,
}

impl FieldPicture<'_> {
    fn color(&self, x: f64) -> RGBColor {
        let (lo, hi) = self.range;
        field_colour(((x - lo) / (hi - lo)).clamp(0.0, 1.0), self.diverging)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let e = |e: String| Error::Other(format!("drawing a field picture failed: {e}"));
        let (w, h) = (self.picture.w, self.picture.h);
        let [_, _, mt, mb] = self.picture.margins;
        let bar = root.clone().shrink((w - 145, mt), (145, h - mt - mb));
        let mut chart = sample_chart(root, &self.picture, &self.title)?;
        let radius = (0.45 * 8.0) as i32;
        chart
            .draw_series(
                self.pos
                    .iter()
                    .zip(self.values)
                    .map(|(&p, &x)| Circle::new(p, radius, self.color(x).filled())),
            )
            .map_err(|x| e(x.to_string()))?;
        // Colour bar, numbered in the unit of its label.
        let (lo, hi) = self.range;
        let (label, k) = bar_scale(self.field, lo.abs().max(hi.abs()));
        let (slo, shi) = (lo * k, hi * k);
        let decimals = tick_decimals(slo, shi, 10);
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(20)
            .margin_bottom(20)
            .margin_right(10)
            .margin_left(5)
            .y_label_area_size(75)
            .build_cartesian_2d(0.0..1.0, slo..shi)
            .map_err(|x| e(x.to_string()))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(label)
            .axis_desc_style((FONT, 14))
            .y_label_style((FONT, 12))
            .y_label_formatter(&|y| tick_label(*y, decimals))
            .draw()
            .map_err(|x| e(x.to_string()))?;
        let steps = 200;
        cb.draw_series((0..steps).map(|i| {
            let (a, b) = (
                lo + (hi - lo) * i as f64 / steps as f64,
                lo + (hi - lo) * (i + 1) as f64 / steps as f64,
            );
            Rectangle::new(
                [(0.0, a * k), (1.0, b * k)],
                self.color(0.5 * (a + b)).filled(),
            )
        }))
        .map_err(|x| e(x.to_string()))?;
        Ok(())
    }
}
