//! What every picture shares: the UAVs' colours, the embedded font, PNG and SVG from one
//! drawing routine, axes with a light grid, legends and labelled lines.

use std::sync::Once;

use anyhow::anyhow;
use plotters::{
    coord::{types::RangedCoordf64, Shift},
    prelude::*,
};

/// Colours of UAV 0, 1, ... (numbered from 0, as the scenario's `agent` keys and the CSVs
/// count them; the paper's UAV 1, 2, ...) as the paper draws them (blue, black, magenta,
/// cyan, brown), then more.
const UAV_COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(0, 0, 0),
    RGBColor(200, 0, 200),
    RGBColor(0, 190, 210),
    RGBColor(140, 80, 30),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// The colour of UAV `i` in every picture (plots, frames).
pub fn colour(i: usize) -> RGBColor {
    UAV_COLOURS[i % UAV_COLOURS.len()]
}

/// A labelled, coloured line of `(x, y)` points.
pub type Line = (String, RGBColor, Vec<(f64, f64)>);

/// Registers the embedded font once per process (PNG text needs no system fonts).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans, embedded by the `dejavu` crate: PNG text needs no system fonts.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

/// A plotters error as an `anyhow` one.
pub fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

/// Draws `$draw(area, args…)` into `DIR/STEM.png` and `DIR/STEM.svg`.
macro_rules! png_and_svg_impl {
    ($dir:expr, $stem:expr, $size:expr, $draw:ident ( $($arg:expr),* )) => {{
        let png = $dir.join(format!("{}.png", $stem));
        $draw(BitMapBackend::new(&png, $size).into_drawing_area(), $($arg),*)?;
        let svg = $dir.join(format!("{}.svg", $stem));
        $draw(SVGBackend::new(&svg, $size).into_drawing_area(), $($arg),*)?;
    }};
}

pub(crate) use png_and_svg_impl as png_and_svg;

pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A chart with a caption, labelled axes and a light grid over `(x0, x1, y0, y1)`.
pub(crate) fn axes<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    caption_size: u32,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    x_desc: &str,
    y_desc: &str,
) -> anyhow::Result<Chart<'a, DB>> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", caption_size))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(85)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

pub(crate) fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(plot_err)
}

/// Smallest box `(x0, x1, y0, y1)` holding every point; `None` when there is none.
pub(crate) fn extent(points: impl Iterator<Item = (f64, f64)>) -> Option<(f64, f64, f64, f64)> {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    (x0 <= x1).then_some((x0, x1, y0, y1))
}

pub(crate) fn range(series: &[Vec<(f64, f64)>]) -> (f64, f64, f64, f64) {
    let Some((x0, x1, y0, y1)) = extent(series.iter().flatten().copied()) else {
        return (0.0, 1.0, 0.0, 1.0);
    };
    // A flat series gets an axis the labels can tell apart.
    let pad = if y1 - y0 > 1e-6 { 0.05 * (y1 - y0) } else { 0.5 * y0.abs().max(1.0) };
    (x0, x1.max(x0 + 1e-6), y0 - pad, y1 + pad)
}

/// Labelled lines on one chart; `x_desc` names the horizontal axis.
pub fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    (x_desc, y_desc): (&str, &str),
    lines: &[Line],
    legend_at: SeriesLabelPosition,
) -> anyhow::Result<()> {
    let all: Vec<Vec<(f64, f64)>> = lines.iter().map(|l| l.2.clone()).collect();
    let mut chart = axes(area, caption, 18, range(&all), x_desc, y_desc)?;
    for (label, c, pts) in lines {
        let style = c.stroke_width(2);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))
            .map_err(plot_err)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    legend(&mut chart, legend_at)
}
