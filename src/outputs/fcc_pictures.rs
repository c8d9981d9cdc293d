//! Pictures of an FCC run at its last step, drawn at the sites (the undeformed block):
//! `crack.png`, every broken bond projected on the impact face (the layers' plane, as seen
//! from above layer 0) and coloured by its depth below it; `crack_sections.png`, the
//! broken bonds within half a layer spacing of each of up to four depths (`--sections`;
//! by default the middles of the block's quarters), one panel each; `crack.gif`, the
//! projection as the run goes. Pre-broken bonds are grey. PNG and SVG alike.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::engine::{INTACT, PREBROKEN};
use crate::error::{Error, Result};
use crate::outputs::canvas::{draw_rgb, draw_svg, encode_png, register_font, Picture, FONT};
use crate::sample_fcc::FccSample;

const UM: f64 = 1e6;
const GREY: RGBColor = RGBColor(190, 190, 190);
const RED: RGBColor = RGBColor(200, 30, 40);

fn err(e: impl std::fmt::Display) -> Error {
    Error::Other(format!("drawing an fcc crack picture failed: {e}"))
}

/// A broken bond as drawn: its ends on the face (um), its midpoint's depth (um), and
/// whether it was broken before the run.
struct Segment {
    ends: [(f64, f64); 2],
    depth: f64,
    prebroken: bool,
}

fn segments(s: &FccSample, states: &[u32]) -> Vec<Segment> {
    let l = &s.lattice;
    (0..l.n_bonds())
        .filter(|&b| states[b] != INTACT)
        .map(|b| {
            // From the first end along the bond (across a periodic seam, beside it).
            let a = l.site(l.bonds[b][0] as usize);
            let r = l.reference_vector(b);
            let c = [a[0] + r[0], a[1] + r[1], a[2] + r[2]];
            Segment {
                ends: [(a[0] * UM, a[1] * UM), (c[0] * UM, c[1] * UM)],
                depth: 0.5 * (a[2] + c[2]) * UM,
                prebroken: states[b] == PREBROKEN,
            }
        })
        .collect()
}

/// Depths (um) of the four sections: the middle layers of the block's quarters.
pub fn section_depths(s: &FccSample) -> Vec<f64> {
    let nz = s.lattice.nz;
    let h = s.lattice.layer_spacing() * UM;
    let mut k: Vec<usize> = (0..4).map(|i| ((2 * i + 1) * nz) / 8).collect();
    k.dedup();
    k.into_iter().map(|k| k as f64 * h).collect()
}

/// Checks section depths (um): at most four, each within the block.
pub fn check_sections(s: &FccSample, depths: &[f64]) -> Result<()> {
    let deepest = (s.lattice.nz - 1) as f64 * s.lattice.layer_spacing() * UM;
    if depths.len() > 4
        || depths
            .iter()
            .any(|d| !(d.is_finite() && (0.0..=deepest).contains(d)))
    {
        return Err(Error::config(
            "--sections",
            format!(
                "give 1 to 4 depths between 0 and {deepest:.3} um (the last layer), got {depths:?}"
            ),
        ));
    }
    Ok(())
}

/// `crack.png` and `crack_sections.png` of the break states `states`, sectioned at
/// `depths` (um; empty: [`section_depths`]).
pub fn crack_pictures(s: &FccSample, states: &[u32], depths: &[f64]) -> Result<[Picture; 2]> {
    Ok([
        face_picture(s, states)?,
        sections_picture(s, states, depths)?,
    ])
}

/// `crack.png`: every broken bond of `states` projected on the impact face, coloured by
/// depth (also a frame's `frames/crack_STEP.png`).
pub fn face_picture(s: &FccSample, states: &[u32]) -> Result<Picture> {
    register_font();
    let segs = segments(s, states);
    let ext = s.lattice.extent().map(|v| v * UM);
    let (w, h) = projection_size(ext);
    let title = projection_title(s, &segs, None);
    let png = encode_png(
        w,
        h,
        draw_rgb(w, h, |root| projection(root, &segs, ext, &title))?,
    )?;
    let svg = draw_svg(w, h, |root| projection(root, &segs, ext, &title))?;
    Ok(Picture { png, svg })
}

/// `crack_sections.png`: the broken bonds of `states` within half a layer spacing of each
/// of `depths` (um; empty: [`section_depths`]).
pub fn sections_picture(s: &FccSample, states: &[u32], depths: &[f64]) -> Result<Picture> {
    register_font();
    let segs = segments(s, states);
    let ext = s.lattice.extent().map(|v| v * UM);
    let (_, h) = projection_size(ext);
    let depths = if depths.is_empty() {
        section_depths(s)
    } else {
        depths.to_vec()
    };
    let half = 0.5 * s.lattice.layer_spacing() * UM + 1e-9;
    let (sw, sh) = (1200u32, (2.0 * (h as f64 - 60.0) * 0.62) as u32 + 80);
    let png = encode_png(
        sw,
        sh,
        draw_rgb(sw, sh, |root| sections(root, &segs, ext, &depths, half))?,
    )?;
    let svg = draw_svg(sw, sh, |root| sections(root, &segs, ext, &depths, half))?;
    Ok(Picture { png, svg })
}

/// Size of the projection picture of a block of extent `ext` (um).
fn projection_size(ext: [f64; 3]) -> (u32, u32) {
    (
        900u32,
        (900.0 * (ext[1] / ext[0]).clamp(0.4, 2.0)) as u32 + 60,
    )
}

/// The projection's title; at `step`, for a frame of an animation.
fn projection_title(s: &FccSample, segs: &[Segment], step: Option<u32>) -> String {
    let n_run = segs.iter().filter(|g| !g.prebroken).count();
    let when = match step {
        Some(n) => format!("by step {n} ({:.1} ns)", n as f64 * s.dt * 1e9),
        None => "during the run".into(),
    };
    format!(
        "{} fcc {} x {} x {}: {n_run} bonds broken {when}, seen from the impact face",
        s.material.name, s.lattice.nx, s.lattice.ny, s.lattice.nz
    )
}

/// `crack.gif`: the projection at `n` steps evenly spaced over the run's `steps`, `ms` per
/// frame (the last held four times as long), from the run's final break states.
pub fn crack_gif(s: &FccSample, states: &[u32], steps: u32, n: u32, ms: u32) -> Result<Vec<u8>> {
    use image::codecs::gif::{GifEncoder, Repeat};
    use image::{Delay, Frame};
    register_font();
    let ext = s.lattice.extent().map(|v| v * UM);
    let (w, h) = projection_size(ext);
    let mut bytes = Vec::new();
    {
        let mut enc = GifEncoder::new_with_speed(&mut bytes, 10);
        let gif = |e: image::ImageError| Error::Other(format!("GIF: {e}"));
        enc.set_repeat(Repeat::Infinite).map_err(gif)?;
        for i in 1..=n.max(1) {
            let step = (steps as u64 * i as u64 / n.max(1) as u64) as u32;
            let now: Vec<u32> = states
                .iter()
                .map(|&b| if b != INTACT && b <= step { b } else { INTACT })
                .collect();
            let segs = segments(s, &now);
            let title = projection_title(s, &segs, Some(step));
            let rgb = draw_rgb(w, h, |root| projection(root, &segs, ext, &title))?;
            let img = image::RgbImage::from_raw(w, h, rgb)
                .ok_or_else(|| err("a frame of the wrong size"))?;
            let delay = if i == n { 4 * ms } else { ms };
            enc.encode_frame(Frame::from_parts(
                image::DynamicImage::ImageRgb8(img).to_rgba8(),
                0,
                0,
                Delay::from_numer_denom_ms(delay, 1),
            ))
            .map_err(gif)?;
        }
    }
    Ok(bytes)
}

fn projection<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    segs: &[Segment],
    ext: [f64; 3],
    title: &str,
) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    let (chart_area, bar) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 110);
    let colour = |d: f64| ViridisRGB::get_color((d / ext[2].max(1e-9)).clamp(0.0, 1.0));
    panel(&chart_area, segs, ext, title, &|g: &Segment| {
        Some(if g.prebroken { GREY } else { colour(g.depth) })
    })?;
    // The colour bar: depth below the impact face.
    let (_, bh) = bar.dim_in_pixel();
    let (y0, y1) = (60i32, bh as i32 - 60);
    for y in y0..y1 {
        let t = (y - y0) as f64 / (y1 - y0) as f64;
        bar.draw(&Rectangle::new(
            [(20, y), (45, y + 1)],
            ViridisRGB::get_color(t).filled(),
        ))
        .map_err(err)?;
    }
    let font = (FONT, 13).into_font();
    for (y, text) in [
        (y0 - 18, "depth (um)".to_string()),
        (y0, "0".to_string()),
        (y1 - 12, format!("{:.0}", ext[2])),
    ] {
        bar.draw(&Text::new(text, (50, y), font.clone()))
            .map_err(err)?;
    }
    Ok(())
}

fn sections<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    segs: &[Segment],
    ext: [f64; 3],
    depths: &[f64],
    half: f64,
) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    for (area, &z) in root.split_evenly((2, 2)).iter().zip(depths) {
        let n = segs.iter().filter(|g| (g.depth - z).abs() <= half).count();
        let title = format!("section at depth {z:.0} um: {n} broken bonds");
        panel(area, segs, ext, &title, &|g: &Segment| {
            ((g.depth - z).abs() <= half).then_some(if g.prebroken { GREY } else { RED })
        })?;
    }
    Ok(())
}

/// One chart of the face, x and y in um, with the segments `colour` gives a colour.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    segs: &[Segment],
    ext: [f64; 3],
    title: &str,
    colour: &dyn Fn(&Segment) -> Option<RGBColor>,
) -> Result<()> {
    let pad = 10.0;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 15))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(48)
        .build_cartesian_2d(-pad..ext[0] + pad, -pad..ext[1] + pad)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (um)")
        .y_desc("y (um)")
        .label_style((FONT, 12))
        .draw()
        .map_err(err)?;
    // Deepest first, so the bonds nearest the face are drawn on top.
    let mut order: Vec<&Segment> = segs.iter().collect();
    order.sort_by(|a, b| b.depth.total_cmp(&a.depth));
    chart
        .draw_series(order.into_iter().filter_map(|g| {
            colour(g).map(|c| PathElement::new(g.ends.to_vec(), c.stroke_width(2)))
        }))
        .map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block() -> FccSample {
        let mut c = crate::RunConfig::default();
        c.lattice.kind = crate::config::LatticeKind::Fcc;
        (c.lattice.nx, c.lattice.ny, c.lattice.nz) = (8, 8, 6);
        c.microstructure.microcracks.fraction = Some(0.0);
        FccSample::build(&c).unwrap()
    }

    /// Each polyline's stroke colour in an SVG, as `#RRGGBB`.
    fn strokes(svg: &str) -> Vec<String> {
        svg.split("<polyline")
            .skip(1)
            .filter_map(|p| {
                let i = p.find("stroke=\"#")? + 8;
                Some(p[i..i + 7].to_uppercase())
            })
            .collect()
    }

    fn hex(c: RGBColor) -> String {
        format!("#{:02X}{:02X}{:02X}", c.0, c.1, c.2)
    }

    #[test]
    fn a_section_at_a_layer_shows_every_broken_bond_with_an_end_in_it() {
        let s = block();
        let l = &s.lattice;
        // Every third bond broken at step 5: in layers, between them, at every depth.
        let states: Vec<u32> = (0..l.n_bonds())
            .map(|b| if b % 3 == 0 { 5 } else { INTACT })
            .collect();
        let h = l.layer_spacing() * UM;
        let [_, sections] = crack_pictures(&s, &states, &[h, 3.0 * h]).unwrap();
        for k in [1, 3] {
            let touching = (0..l.n_bonds())
                .filter(|&b| states[b] != INTACT)
                .filter(|&b| l.bonds[b].iter().any(|&p| l.ijk(p as usize)[2] == k))
                .count();
            assert!(touching > 10);
            let title = format!(
                "section at depth {:.0} um: {touching} broken bonds",
                k as f64 * h
            );
            assert!(sections.svg.contains(&title), "layer {k}: {title}");
        }
    }

    #[test]
    fn the_face_view_colours_a_bond_by_its_depth() {
        let s = block();
        let l = &s.lattice;
        let in_layer = |k: usize| -> Vec<u32> {
            (0..l.n_bonds())
                .map(|b| {
                    let [p, q] = l.bonds[b].map(|p| l.ijk(p as usize)[2]);
                    if p == k && q == k {
                        7
                    } else {
                        INTACT
                    }
                })
                .collect()
        };
        let ext = l.extent().map(|v| v * UM);
        let at = |d: f64| hex(ViridisRGB::get_color((d / ext[2]).clamp(0.0, 1.0)));
        let (top, bottom) = (at(0.0), at(ext[2]));
        assert_ne!(top, bottom);
        // Layer 0's bonds in the colour of depth 0, the last layer's in that of the
        // deepest; pre-broken bonds grey whatever their depth.
        let face = |states: &[u32]| strokes(&crack_pictures(&s, states, &[]).unwrap()[0].svg);
        let shallow = face(&in_layer(0));
        assert!(shallow.iter().filter(|c| **c == top).count() > 10);
        assert!(!shallow.contains(&bottom));
        let deep = face(&in_layer(l.nz - 1));
        assert!(deep.iter().filter(|c| **c == bottom).count() > 10);
        assert!(!deep.contains(&top));
        let pre: Vec<u32> = in_layer(0)
            .iter()
            .map(|&x| if x == INTACT { INTACT } else { PREBROKEN })
            .collect();
        let grey = face(&pre);
        assert!(grey.iter().filter(|c| **c == hex(GREY)).count() > 10);
        assert!(!grey.contains(&top));
    }
}
