//! Grain-map outputs of `brittle grains`: `grains.png` (each site's cell in its grain's
//! colour, grain boundaries drawn), `grains_map.png` (plain map, one distinct colour per
//! grain, readable back as `microstructure.grains.map`), `grains.csv` (ids) and
//! `grains.json` (statistics).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};
use crate::microstructure::grains::grain_colour;
use crate::microstructure::GrainInfo;
use crate::model::ClassKind;
use crate::outputs::canvas::{
    boundary_edge, draw_legend, draw_rgb, draw_svg, encode_png, register_font, sample_chart,
    Picture, SampleFrame,
};
use crate::outputs::write_atomic;
use crate::sample::Sample;

/// Renders the grains of a sample as PNG bytes, `pixels_per_spacing` pixels per r0.
pub fn render_png(sample: &Sample, title: &str, pixels_per_spacing: f64) -> Result<Vec<u8>> {
    Ok(render(sample, title, pixels_per_spacing)?.png)
}

/// Renders the grains of a sample as PNG and SVG, `pixels_per_spacing` pixels per r0.
pub fn render(sample: &Sample, title: &str, pixels_per_spacing: f64) -> Result<Picture> {
    register_font();
    let ids = sample
        .microstructure
        .grain_of_particle
        .as_ref()
        .ok_or_else(|| Error::Other("the sample has no grains".into()))?;
    let frame = SampleFrame::new(&sample.lattice, pixels_per_spacing, 1.0, 0);
    let (w, h) = (frame.w, frame.h);
    let png = encode_png(
        w,
        h,
        draw_rgb(w, h, |r| draw(r, &frame, sample, ids, title))?,
    )?;
    let svg = draw_svg(w, h, |r| draw(r, &frame, sample, ids, title))?;
    Ok(Picture { png, svg })
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &SampleFrame,
    sample: &Sample,
    ids: &[u32],
    title: &str,
) -> Result<()> {
    let l = &sample.lattice;
    let micro = &sample.microstructure;
    let um = 1e6;
    let r0 = l.spacing * um;
    let draw_err = |e: String| Error::Other(format!("drawing the grain map failed: {e}"));
    {
        let mut chart = sample_chart(root, frame, title)?;
        // Each site's Voronoi cell, a hexagon of circumradius r0 / sqrt 3.
        let rad = r0 / 3f64.sqrt();
        let corners: Vec<(f64, f64)> = (0..6)
            .map(|k| {
                let a = (30.0 + 60.0 * k as f64).to_radians();
                (rad * a.cos(), rad * a.sin())
            })
            .collect();
        chart
            .draw_series((0..l.n_particles()).map(|p| {
                let [x, y] = l.site(p);
                let [r, g, b] = grain_colour(ids[p]);
                // Lightened for display; the plain map keeps the exact colours.
                let c = RGBColor(
                    ((r as u16 + 255) / 2) as u8,
                    ((g as u16 + 255) / 2) as u8,
                    ((b as u16 + 255) / 2) as u8,
                );
                Polygon::new(
                    corners
                        .iter()
                        .map(|(dx, dy)| (x * um + dx, y * um + dy))
                        .collect::<Vec<_>>(),
                    c.filled(),
                )
            }))
            .map_err(|e| draw_err(e.to_string()))?;
        let edges: Vec<_> = (0..l.n_bonds())
            .filter(|&b| micro.classes[micro.bond_class[b] as usize].kind == ClassKind::Boundary)
            .map(|b| boundary_edge(l, b))
            .collect();
        let n = edges.len();
        chart
            .draw_series(
                edges
                    .into_iter()
                    .map(|s| PathElement::new(s, BLACK.stroke_width(1))),
            )
            .map_err(|e| draw_err(e.to_string()))?
            .label(format!("grain-boundary bonds ({n})"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], BLACK.stroke_width(2)));
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// Writes `grains.png`, `grains_map.png`, `grains.csv` and `grains.json` into `dir`.
pub fn write_grains(dir: &Path, sample: &Sample) -> Result<GrainInfo> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let micro = &sample.microstructure;
    let info = micro
        .grains
        .clone()
        .ok_or_else(|| Error::Other("the sample has no grains".into()))?;
    let map = micro.grain_map(&sample.lattice).expect("grains have a map");
    let title = format!(
        "{} grains, R = {:.2} r0{}, {} GB bonds, seed {}",
        info.n_grains,
        info.radius,
        info.target_radius
            .map_or(String::new(), |t| format!(" (target {t})")),
        info.n_gb_bonds,
        info.seed
    );
    render(sample, &title, 8.0)?.write(&dir.join("grains.png"))?;
    write_atomic(&dir.join("grains_map.png"), &map.to_png(&sample.lattice)?)?;
    write_atomic(&dir.join("grains.csv"), map.to_csv().as_bytes())?;
    let json = serde_json::to_string_pretty(&info).expect("grain info serialises");
    write_atomic(&dir.join("grains.json"), json.as_bytes())?;
    Ok(info)
}
