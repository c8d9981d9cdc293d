//! Crack growth over time: crack maps at chosen steps, a panel of them side by side, and
//! an animated GIF. All drawn from the run's final break steps, which hold every bond's
//! break time.

use std::path::Path;

use image::{Delay, Frame as GifFrame, RgbImage, RgbaImage};

use crate::error::{Error, Result};
use crate::outputs::crackmap::{condition_title, render_rgb, ColorBy, CrackMapOptions};
use crate::sample::Sample;

/// The crack map at `step` as an image, titled with the step and time.
pub fn crack_at(
    sample: &Sample,
    break_steps: &[u32],
    step: u32,
    pixels_per_spacing: f64,
    color_by: ColorBy,
) -> Result<RgbImage> {
    let opts = CrackMapOptions {
        up_to_step: step,
        title: condition_title(sample, step),
        pixels_per_spacing,
        color_by,
    };
    let (w, h, rgb) = render_rgb(sample, break_steps, &opts)?;
    RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| Error::Other("crack map buffer size mismatch".into()))
}

/// Images laid side by side (same heights).
pub fn panel(images: &[RgbImage]) -> RgbImage {
    let w: u32 = images.iter().map(|i| i.width()).sum();
    let h = images.iter().map(|i| i.height()).max().unwrap_or(1);
    let mut out = RgbImage::from_pixel(w.max(1), h, image::Rgb([255, 255, 255]));
    let mut x = 0;
    for img in images {
        image::imageops::replace(&mut out, img, x as i64, 0);
        x += img.width();
    }
    out
}

/// Encodes `img` as PNG into `path` atomically.
pub fn save_png(img: &RgbImage, path: &Path) -> Result<()> {
    let bytes =
        crate::outputs::canvas::encode_png(img.width(), img.height(), img.as_raw().clone())?;
    crate::outputs::write_atomic(path, &bytes)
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
            let img = crack_at(sample, break_steps, step, 4.0, color_by)?;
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
