//! What every picture shares: the bundled font and PNG encoding, and the common frame of
//! every picture of the sample (a title in the top margin, x and depth axes in
//! micrometres, a plot area with one scale in x and y, grain-boundary edges).

use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::{Error, Result};
use crate::lattice::Lattice;

/// Font family name under which the bundled DejaVu Sans is registered.
pub const FONT: &str = "sans-serif";

/// Registers the bundled font with plotters (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_err() {
            panic!("bundled font is not a valid TrueType font");
        }
    });
}

/// Encodes an RGB buffer as PNG.
pub fn encode_png(w: u32, h: u32, rgb: Vec<u8>) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| Error::Other("image buffer size mismatch".into()))?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| Error::Other(format!("PNG encoding failed: {e}")))?;
    Ok(out.into_inner())
}

/// Pixel layout of a sample picture.
#[derive(Clone, Copy, Debug)]
pub struct SampleFrame {
    /// Picture width, px.
    pub w: u32,
    /// Picture height, px.
    pub h: u32,
    /// Margins around the plot area: left, right, top, bottom (px).
    pub margins: [u32; 4],
    /// Sample width and height (site bounding box), um.
    pub size_um: [f64; 2],
    /// Space drawn around the sample, um.
    pub pad_um: f64,
}

/// Left, right, top and bottom margins of a sample picture, px.
pub const MARGINS: [u32; 4] = [70, 20, 40, 55];

impl SampleFrame {
    /// A frame at `pixels_per_spacing` px per r0, `pad_spacings` spacings around the
    /// sample, and `extra_right` px more on the right (for a colour bar).
    pub fn new(l: &Lattice, pixels_per_spacing: f64, pad_spacings: f64, extra_right: u32) -> Self {
        let um = 1e6;
        let [ex, ey] = l.extent();
        let (sx, sy) = (ex * um, ey * um);
        let px_per_um = pixels_per_spacing / (l.spacing * um);
        let pad = pad_spacings * l.spacing * um;
        let plot_w = ((sx + 2.0 * pad) * px_per_um).ceil() as u32;
        let plot_h = ((sy + 2.0 * pad) * px_per_um).ceil() as u32;
        let [ml, mr, mt, mb] = MARGINS;
        let mr = mr + extra_right;
        SampleFrame {
            w: plot_w + ml + mr,
            h: plot_h + mt + mb,
            margins: [ml, mr, mt, mb],
            size_um: [sx, sy],
            pad_um: pad,
        }
    }

    /// A white RGB buffer of the picture's size.
    pub fn buffer(&self) -> Vec<u8> {
        vec![255u8; (self.w * self.h * 3) as usize]
    }
}

/// A chart in micrometres: x to the right, depth below the impacted surface downwards.
pub type SampleChart<'a> =
    ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Wraps a drawing error.
pub fn draw_err(what: &str) -> impl Fn(String) -> Error + '_ {
    move |e| Error::Other(format!("drawing {what} failed: {e}"))
}

/// Draws the title and the axes on `root` and returns the chart of the plot area.
pub fn sample_chart<'a>(
    root: &DrawingArea<BitMapBackend<'a>, Shift>,
    f: &SampleFrame,
    title: &str,
) -> Result<SampleChart<'a>> {
    let err = draw_err("a sample picture");
    let [ml, mr, mt, mb] = f.margins;
    let (title_area, body) = root.split_vertically(mt);
    title_area
        .draw(&Text::new(
            title.to_string(),
            (f.w as i32 / 2, mt as i32 / 2),
            TextStyle::from((FONT, 18).into_font()).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(|e| err(e.to_string()))?;
    let ([sx, sy], pad) = (f.size_um, f.pad_um);
    let mut chart = ChartBuilder::on(&body)
        .margin_left(5)
        .margin_right(mr)
        .margin_top(0)
        .margin_bottom(10)
        .x_label_area_size(mb - 10)
        .y_label_area_size(ml - 5)
        .build_cartesian_2d(-pad..sx + pad, sy + pad..-pad)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (µm)")
        .y_desc("depth below impact surface (µm)")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(|e| err(e.to_string()))?;
    Ok(chart)
}

/// Draws the legend of a sample picture's labelled series, in the lower right.
pub fn draw_legend(chart: &mut SampleChart<'_>) -> Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .draw()
        .map_err(|e| draw_err("a legend")(e.to_string()))
}

/// The edge between the Voronoi cells of a bond's two sites (its perpendicular bisector,
/// `r0 / sqrt 3` long), in micrometres: drawn for grain-boundary bonds, these segments
/// outline the grains.
pub fn boundary_edge(l: &Lattice, b: usize) -> [(f64, f64); 2] {
    let um = 1e6;
    let bond = l.bonds[b];
    let (p, q) = (l.site(bond.p as usize), l.site(bond.q as usize));
    let (mx, my) = (0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1]));
    // Perpendicular of (q - p), scaled to half the edge length r0 / (2 sqrt 3).
    let s = 0.5 / 3f64.sqrt();
    let (nx, ny) = (-(q[1] - p[1]) * s, (q[0] - p[0]) * s);
    [
        ((mx - nx) * um, (my - ny) * um),
        ((mx + nx) * um, (my + ny) * um),
    ]
}
