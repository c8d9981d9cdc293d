//! Crack growth over time: crack maps at chosen steps, a panel of them side by side (each
//! as PNG and SVG), and an animated GIF. All drawn from the run's final break steps, which
//! hold every bond's break time.

use std::path::Path;

use image::{Delay, Frame as GifFrame, RgbImage, RgbaImage};

use crate::error::{Error, Result};
use crate::lattice::Lattice;
use crate::outputs::crackmap::{condition_title, render_rgb, render_svg, ColorBy, CrackMapOptions};
use crate::sample::Sample;

/// A crack picture as pixels and as an SVG document of the same layout.
#[derive(Clone, Debug)]
pub struct CrackImage {
    /// The pixels.
    pub img: RgbImage,
    /// The SVG document.
    pub svg: String,
}

fn options(
    sample: &Sample,
    step: u32,
    pixels_per_spacing: f64,
    color_by: ColorBy,
) -> CrackMapOptions {
    CrackMapOptions {
        up_to_step: step,
        title: condition_title(sample, step),
        pixels_per_spacing,
        color_by,
    }
}

fn crack_rgb(sample: &Sample, break_steps: &[u32], opts: &CrackMapOptions) -> Result<RgbImage> {
    let (w, h, rgb) = render_rgb(sample, break_steps, opts)?;
    RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| Error::Other("crack map buffer size mismatch".into()))
}

/// The crack map at `step` as an image and SVG, titled with the step and time.
pub fn crack_at(
    sample: &Sample,
    break_steps: &[u32],
    step: u32,
    pixels_per_spacing: f64,
    color_by: ColorBy,
) -> Result<CrackImage> {
    let opts = options(sample, step, pixels_per_spacing, color_by);
    Ok(CrackImage {
        img: crack_rgb(sample, break_steps, &opts)?,
        svg: render_svg(sample, break_steps, &opts)?,
    })
}

/// The scale, px per r0, of each of `frames` crack maps of lattice `l` in a panel: the
/// frames' own `pixels_per_spacing` (within [`crate::outputs::canvas::pixel_budget`])
/// where the panel's area stays within one picture's budget ([`MAX_SAMPLE_PIXELS`]
/// squared), else less, so the panel of a large sample's many frames holds tens of MB,
/// not gigabytes.
///
/// [`MAX_SAMPLE_PIXELS`]: crate::resources::MAX_SAMPLE_PIXELS
pub fn panel_scale(l: &Lattice, frames: usize, pixels_per_spacing: f64) -> f64 {
    let [ex, ey] = l.extent().map(|v| v / l.spacing);
    let area = (ex.max(1.0) * ey.max(1.0)) * frames.max(1) as f64;
    let fits = crate::resources::MAX_SAMPLE_PIXELS / area.sqrt();
    crate::outputs::canvas::pixel_budget(l, pixels_per_spacing).min(fits)
}

/// Pictures laid side by side (same heights), in both formats.
pub fn panel(images: &[CrackImage]) -> CrackImage {
    let w: u32 = images.iter().map(|i| i.img.width()).sum();
    let h = images.iter().map(|i| i.img.height()).max().unwrap_or(1);
    let mut out = RgbImage::from_pixel(w.max(1), h, image::Rgb([255, 255, 255]));
    let mut svg = format!(
        "<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         xmlns=\"http://www.w3.org/2000/svg\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"#FFFFFF\"/>\n",
        w = w.max(1)
    );
    let mut x = 0;
    for i in images {
        image::imageops::replace(&mut out, &i.img, x as i64, 0);
        // Each map's own SVG, nested at its offset (the XML prolog, if any, dropped).
        let inner = i.svg.trim_start();
        let inner = match inner.strip_prefix("<?xml") {
            Some(rest) => rest.split_once("?>").map_or(rest, |(_, r)| r).trim_start(),
            None => inner,
        };
        svg.push_str(&format!(
            "<g transform=\"translate({x},0)\">\n{inner}\n</g>\n"
        ));
        x += i.img.width();
    }
    svg.push_str("</svg>\n");
    CrackImage { img: out, svg }
}

/// Encodes `pic` as PNG into `path` and writes its SVG next to it (same name, `.svg`),
/// each atomically.
pub fn save_png(pic: &CrackImage, path: &Path) -> Result<()> {
    let png = crate::outputs::canvas::encode_png(
        pic.img.width(),
        pic.img.height(),
        pic.img.as_raw().clone(),
    )?;
    crate::outputs::canvas::Picture {
        png,
        svg: pic.svg.clone(),
    }
    .write(path)
}

/// An animated GIF of crack growth: `n` maps evenly spaced over the run, `ms` per frame.
pub fn crack_gif(
    sample: &Sample,
    break_steps: &[u32],
    n: u32,
    ms: u32,
    color_by: ColorBy,
    path: &Path,
) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = image::codecs::gif::GifEncoder::new_with_speed(&mut bytes, 10);
        enc.set_repeat(image::codecs::gif::Repeat::Infinite)
            .map_err(|e| Error::Other(format!("GIF: {e}")))?;
        for i in 1..=n {
            let step = (sample.steps as u64 * i as u64 / n as u64) as u32;
            let img = crack_rgb(sample, break_steps, &options(sample, step, 4.0, color_by))?;
            let rgba: RgbaImage = image::DynamicImage::ImageRgb8(img).to_rgba8();
            let delay = if i == n { 4 * ms } else { ms };
            enc.encode_frame(GifFrame::from_parts(
                rgba,
                0,
                0,
                Delay::from_numer_denom_ms(delay, 1),
            ))
            .map_err(|e| Error::Other(format!("GIF: {e}")))?;
        }
    }
    crate::outputs::write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panel_of_many_large_frames_stays_within_one_pictures_area() {
        // A 100 x 101 sample's frames keep their scale: 10 of them are about 5 Mpx.
        let small = Lattice::new(100, 101, 1e-5).unwrap();
        assert_eq!(panel_scale(&small, 10, 6.0), 6.0);
        // A 2000 x 2001 sample's 8 frames: their own scale is the budget's 2.05 px per
        // r0 (27 Mpx each); in the panel less, so 8 of them make one 4096^2 picture.
        let large = Lattice::new(2000, 2001, 1e-5).unwrap();
        let own = crate::outputs::canvas::pixel_budget(&large, 6.0);
        let s = panel_scale(&large, 8, 6.0);
        let [ex, ey] = large.extent().map(|v| v / large.spacing);
        let area = 8.0 * ex * ey * s * s;
        assert!(
            s < own && area <= 4096.0 * 4096.0 * 1.0001,
            "{s} {own} {area:e}"
        );
        assert!(area > 0.99 * 4096.0 * 4096.0);
    }
}
