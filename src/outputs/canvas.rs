//! The common frame of every picture of the sample: a title in the top margin, x and depth
//! axes in micrometres, and a plot area with one scale in x and y.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::{Error, Result};
use crate::lattice::Lattice;
use crate::outputs::crackmap::FONT;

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
