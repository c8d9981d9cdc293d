//! Field pictures of an FCC run at a frame (`brittle run --fields speed,energy,szz
//! --frames ...`): `fields/FIELD_STEP.png|svg`, the particles of the layer nearest each
//! section depth (as `crack_sections.png`) at their sites, coloured by the field with one
//! scale for all four panels: speed, strain energy, or a component of the per-particle
//! virial stress (`sxx` ... `syz`, tension positive, blue to red).

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::engine::INTACT;
use crate::error::{Error, Result};
use crate::model::bond_law::{bond_energy, force_coefficient, strain_measure3};
use crate::model::breaks::acts;
use crate::outputs::canvas::{draw_rgb, draw_svg, encode_png, register_font, Picture, FONT};
use crate::outputs::fcc_export::FccFrame;
use crate::outputs::fields::{bar_scale, field_colour, Field};
use crate::sample_fcc::FccSample;

const UM: f64 = 1e6;

fn err(e: impl std::fmt::Display) -> Error {
    Error::Other(format!("drawing an fcc field picture failed: {e}"))
}

/// Per-particle virial stress `[sxx, syy, szz, sxy, sxz, syz]` at frame `f`, Pa, tension
/// positive: `sigma = (1 / Omega) sum_bonds 1/2 F (x) d`, `Omega = r0^3 / sqrt 2` the
/// volume of a site; each bond gives half to each end, broken bonds count only in
/// compression (as in the engines).
pub fn particle_virial(s: &FccSample, f: &FccFrame) -> Vec<[f64; 6]> {
    let l = &s.lattice;
    let omega = l.spacing.powi(3) / 2f64.sqrt();
    let consts: Vec<_> = s
        .classes
        .iter()
        .map(|c| c.constants::<f64>(l.spacing, s.breaking))
        .collect();
    let mut out = vec![[0.0; 6]; l.n_particles()];
    for (b, &[p, q]) in l.bonds.iter().enumerate() {
        let c = &consts[s.bond_class[b] as usize];
        let (up, uq) = (f.u[p as usize], f.u[q as usize]);
        let du = [uq[0] - up[0], uq[1] - up[1], uq[2] - up[2]];
        let r = l.reference_vector(b);
        let eps = strain_measure3(r, du, c.eps0, c.inv_r0sq);
        if !acts(f.break_steps[b] != INTACT, eps) {
            continue;
        }
        let k = force_coefficient(eps, c.k12);
        let d = [r[0] + du[0], r[1] + du[1], r[2] + du[2]];
        let w = 0.5 * k / omega;
        let t = [
            d[0] * d[0],
            d[1] * d[1],
            d[2] * d[2],
            d[0] * d[1],
            d[0] * d[2],
            d[1] * d[2],
        ];
        for i in [p as usize, q as usize] {
            for (o, t) in out[i].iter_mut().zip(t) {
                *o += w * t;
            }
        }
    }
    out
}

/// Per-particle values of `field` at frame `f`: the speed (m/s), the strain energy (J,
/// half of each acting bond's) or a stress component (GPa), in f64.
pub fn values(s: &FccSample, f: &FccFrame, field: Field) -> Vec<f64> {
    let l = &s.lattice;
    match field {
        Field::Energy => {
            let consts: Vec<_> = s
                .classes
                .iter()
                .map(|c| c.constants::<f64>(l.spacing, s.breaking))
                .collect();
            let mut e = vec![0.0; l.n_particles()];
            for (b, &[p, q]) in l.bonds.iter().enumerate() {
                let c = &consts[s.bond_class[b] as usize];
                let (up, uq) = (f.u[p as usize], f.u[q as usize]);
                let d = [uq[0] - up[0], uq[1] - up[1], uq[2] - up[2]];
                let eps = strain_measure3(l.reference_vector(b), d, c.eps0, c.inv_r0sq);
                if acts(f.break_steps[b] != INTACT, eps) {
                    let half = 0.5 * bond_energy(eps, c.a);
                    e[p as usize] += half;
                    e[q as usize] += half;
                }
            }
            e
        }
        Field::Speed => {
            f.v.iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .collect()
        }
        // GPa, as the 2D fields give them (the colour bar's scale).
        stress => {
            let k = match stress {
                Field::Sxx => 0,
                Field::Syy => 1,
                Field::Szz => 2,
                Field::Sxy => 3,
                Field::Sxz => 4,
                _ => 5,
            };
            particle_virial(s, f).iter().map(|v| v[k] * 1e-9).collect()
        }
    }
}

/// The picture of `field` at frame `f`, in sections at `depths` (um; empty: the quarters'
/// middles).
pub fn field_picture(s: &FccSample, f: &FccFrame, field: Field, depths: &[f64]) -> Result<Picture> {
    register_font();
    let depths = if depths.is_empty() {
        crate::outputs::fcc_pictures::section_depths(s)
    } else {
        depths.to_vec()
    };
    let l = &s.lattice;
    let vals = values(s, f, field);
    let half = 0.5 * l.layer_spacing() * UM + 1e-9;
    // The particles of each section, as (x, y, value).
    let panels: Vec<Vec<(f64, f64, f64)>> = depths
        .iter()
        .map(|&z| {
            (0..l.n_particles())
                .filter(|&p| l.is_present(p))
                .filter_map(|p| {
                    let x = l.site(p);
                    ((x[2] * UM - z).abs() <= half).then_some((x[0] * UM, x[1] * UM, vals[p]))
                })
                .collect()
        })
        .collect();
    let max = panels
        .iter()
        .flatten()
        .map(|t| t.2.abs())
        .fold(0.0, f64::max);
    let ext = l.extent().map(|v| v * UM);
    let (w, h) = (
        1320u32,
        (2.0 * 600.0 * (ext[1] / ext[0]).clamp(0.4, 2.0) * 0.62) as u32 + 80,
    );
    let title = format!(
        "{} at step {} ({:.3} ns)",
        field.name(),
        f.step,
        f.step as f64 * s.dt * 1e9
    );
    let png = encode_png(
        w,
        h,
        draw_rgb(w, h, |root| {
            draw_panels(root, &panels, &depths, ext, max, field, &title)
        })?,
    )?;
    let svg = draw_svg(w, h, |root| {
        draw_panels(root, &panels, &depths, ext, max, field, &title)
    })?;
    Ok(Picture { png, svg })
}

fn draw_panels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Vec<(f64, f64, f64)>],
    depths: &[f64],
    ext: [f64; 3],
    max: f64,
    field: Field,
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 120);
    let main = main.titled(title, (FONT, 17)).map_err(err)?;
    let signed = field.is_stress();
    let colour = |v: f64| {
        let m = max.max(1e-300);
        let t = if signed { 0.5 + 0.5 * v / m } else { v / m };
        field_colour(t.clamp(0.0, 1.0), signed)
    };
    for ((area, pts), &z) in main.split_evenly((2, 2)).iter().zip(panels).zip(depths) {
        let pad = 10.0;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("section at depth {z:.0} um"), (FONT, 14))
            .margin(6)
            .x_label_area_size(30)
            .y_label_area_size(44)
            .build_cartesian_2d(-pad..ext[0] + pad, -pad..ext[1] + pad)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("x (um)")
            .y_desc("y (um)")
            .label_style((FONT, 11))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(
                pts.iter()
                    .map(|&(x, y, v)| Circle::new((x, y), 2, colour(v).filled())),
            )
            .map_err(err)?;
    }
    // The colour bar: 0 (minus the largest magnitude, for a stress) to the largest.
    let (label, k) = bar_scale(field, max);
    let (_, bh) = bar.dim_in_pixel();
    let (y0, y1) = (70i32, bh as i32 - 60);
    for y in y0..y1 {
        let t = 1.0 - (y - y0) as f64 / (y1 - y0) as f64;
        bar.draw(&Rectangle::new(
            [(20, y), (45, y + 1)],
            field_colour(t, signed).filled(),
        ))
        .map_err(err)?;
    }
    let font = (FONT, 13).into_font();
    let low = if signed {
        format!("{:.3}", -max * k)
    } else {
        "0".to_string()
    };
    for (x, y, text) in [
        (4, y0 - 26, label),
        (50, y0, format!("{:.3}", max * k)),
        (50, y1 - 12, low),
    ] {
        bar.draw(&Text::new(text, (x, y), font.clone()))
            .map_err(err)?;
    }
    Ok(())
}
