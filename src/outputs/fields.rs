//! Field pictures: the deformed configuration, displacements magnified by a stated factor,
//! particles coloured by speed, strain energy or a virial stress component, with a colour
//! bar.

use plotters::prelude::*;

use crate::engine::{Frame, INTACT};
use crate::error::{Error, Result};
use crate::model::bond_law::{bond_energy, strain_measure};
use crate::model::breaks::acts;
use crate::observers::stress::particle_virial;
use crate::outputs::canvas::{encode_png, register_font, sample_chart, SampleFrame, FONT};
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
            o => Err(Error::config(
                "--fields",
                format!("unknown field {o:?}; allowed: speed, energy, sxx, syy, sxy"),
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
        }
    }

    fn label(self) -> &'static str {
        match self {
            Field::Speed => "speed (m/s)",
            Field::Energy => "strain energy per particle (J)",
            Field::Sxx => "virial stress σxx (GPa)",
            Field::Syy => "virial stress σyy (GPa)",
            Field::Sxy => "virial stress σxy (GPa)",
        }
    }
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

/// Renders a field picture as PNG bytes. Diverging quantities (stress) use a symmetric
/// blue-white-red scale; others run from the minimum (dark) to the maximum (bright).
pub fn render_png(sample: &Sample, frame: &Frame, field: Field, magnify: f64) -> Result<Vec<u8>> {
    let v = values(sample, frame, field);
    let diverging = matches!(field, Field::Sxx | Field::Syy | Field::Sxy);
    let (lo, hi) = if diverging {
        let m = v.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-30);
        (-m, m)
    } else {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, if hi > lo { hi } else { lo + 1e-30 })
    };
    let color = |x: f64| -> RGBColor {
        let t = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
        if diverging {
            // blue (t=0) -> white (0.5) -> red (1)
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
    };
    let l = &sample.lattice;
    let um = 1e6;
    // 130 px on the right for the colour bar.
    let picture = SampleFrame::new(l, 8.0, 2.0, 130);
    let (w, h) = (picture.w, picture.h);
    let mut buf = picture.buffer();
    register_font();
    let e = |e: String| Error::Other(format!("drawing a field picture failed: {e}"));
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let [_, _, mt, mb] = picture.margins;
        let bar = root.clone().shrink((w - 125, mt), (125, h - mt - mb));
        let title = format!(
            "{} at step {} ({:.1} ns), displacements × {magnify}",
            field.label(),
            frame.step,
            frame.step as f64 * sample.dt * 1e9
        );
        let mut chart = sample_chart(&root, &picture, &title)?;
        let radius = (0.45 * 8.0) as i32;
        chart
            .draw_series((0..l.n_particles()).map(|p| {
                let x = l.site(p);
                let pos = (
                    (x[0] + magnify * frame.state.ux[p]) * um,
                    (x[1] + magnify * frame.state.uy[p]) * um,
                );
                Circle::new(pos, radius, color(v[p]).filled())
            }))
            .map_err(|x| e(x.to_string()))?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(20)
            .margin_bottom(20)
            .margin_right(10)
            .margin_left(5)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|x| e(x.to_string()))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_label_style((FONT, 12))
            .y_label_formatter(&|y| format!("{y:.3e}"))
            .draw()
            .map_err(|x| e(x.to_string()))?;
        let steps = 200;
        cb.draw_series((0..steps).map(|i| {
            let (a, b) = (
                lo + (hi - lo) * i as f64 / steps as f64,
                lo + (hi - lo) * (i + 1) as f64 / steps as f64,
            );
            Rectangle::new([(0.0, a), (1.0, b)], color(0.5 * (a + b)).filled())
        }))
        .map_err(|x| e(x.to_string()))?;
        root.present().map_err(|x| e(x.to_string()))?;
    }
    encode_png(w, h, buf)
}
