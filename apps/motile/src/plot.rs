//! PNG plots of diagnostics time series (plotters, bitmap backend).
//!
//! Text needs a TrueType font; the first of a few standard system fonts that exists is used.
//! Without one the plot is drawn without captions and tick labels rather than not at all.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::report::CliResult;

/// One line of a plot.
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// `(x, y)` points.
    pub points: &'a [(f64, f64)],
}

/// Fonts looked for, in order.
const FONT_PATHS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a system font once; whether one is available.
fn have_font() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        for p in FONT_PATHS {
            if let Ok(bytes) = std::fs::read(p) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        false
    })
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];

/// Draws `series` against a common x axis into a PNG at `path`; `log_y` uses a logarithmic y
/// axis (non-positive values are left out). Whether it was drawn: with no finite point (no
/// positive one on a logarithmic axis) nothing is written.
///
/// # Errors
/// `cannot draw FILE: …` if the chart cannot be drawn, `cannot write FILE: …` (or create,
/// rename) if the file cannot be written.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
    log_y: bool,
) -> CliResult<bool> {
    let keep = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!log_y || y > 0.0);
    let pts: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .filter(keep)
        .collect();
    if pts.is_empty() {
        return Ok(false);
    }
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    if log_y {
        y0 /= 2.0;
        y1 *= 2.0;
    } else {
        let pad = if y1 > y0 {
            0.05 * (y1 - y0)
        } else {
            0.5 * y0.abs().max(1.0)
        };
        y0 -= pad;
        y1 += pad;
    }
    let text = have_font();
    // Drawn in memory, then encoded and written to a temporary name and renamed: a failed
    // write leaves no partial PNG, and its error is the file's (`cannot write FILE: …`).
    let mut pixels = vec![0_u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, HEIGHT)).into_drawing_area();
        draw_chart(
            &root,
            title,
            x_label,
            y_label,
            series,
            log_y,
            text,
            (x0, x1, y0, y1),
        )
        .map_err(|e| {
            format!(
                "cannot draw {}: {}",
                path.display(),
                crate::report::chain(e.as_ref())
            )
        })?;
    }
    let png = encode_png(&pixels)
        .map_err(|e| format!("cannot draw {}: PNG encoding: {e}", path.display()))?;
    motile::mesh::io::write_atomic(path, &png)?;
    Ok(true)
}

/// The size of a plot in pixels.
const WIDTH: u32 = 900;
const HEIGHT: u32 = 560;

/// An RGB image of [`WIDTH`] × [`HEIGHT`] as PNG.
fn encode_png(pixels: &[u8]) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, WIDTH, HEIGHT);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header()?;
    writer.write_image_data(pixels)?;
    writer.finish()?;
    Ok(bytes)
}

/// Draws the chart on `root` (x and y ranges `x0..x1`, `y0..y1`).
#[allow(clippy::too_many_arguments)]
fn draw_chart(
    root: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
    log_y: bool,
    text: bool,
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> CliResult {
    let keep = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!log_y || y > 0.0);
    root.fill(&WHITE)?;
    let mut builder = ChartBuilder::on(root);
    builder
        .margin(15)
        .x_label_area_size(if text { 45 } else { 5 })
        .y_label_area_size(if text { 80 } else { 5 });
    if text {
        builder.caption(title, ("sans-serif", 22));
    }
    let labels = Labels {
        text,
        x_label,
        y_label,
    };
    if log_y {
        let chart = builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
        draw_lines(chart, series, &keep, &labels)?;
    } else {
        let chart = builder.build_cartesian_2d(x0..x1, y0..y1)?;
        draw_lines(chart, series, &keep, &labels)?;
    }
    root.present()?;
    Ok(())
}

struct Labels<'a> {
    text: bool,
    x_label: &'a str,
    y_label: &'a str,
}

/// Draws the mesh, the lines and the legend on a chart with either y axis.
fn draw_lines<'a, 'b: 'a, Y>(
    mut chart: ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, Y>>,
    series: &[Series<'_>],
    keep: &dyn Fn(&(f64, f64)) -> bool,
    labels: &Labels<'_>,
) -> CliResult
where
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    if labels.text {
        mesh.x_desc(labels.x_label).y_desc(labels.y_label);
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw().map_err(text_error)?;
    for (i, s) in series.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let line: Vec<(f64, f64)> = s.points.iter().copied().filter(|p| keep(p)).collect();
        let drawn = chart
            .draw_series(LineSeries::new(line, c.stroke_width(2)))
            .map_err(text_error)?;
        if labels.text {
            drawn
                .label(s.label)
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], c));
        }
    }
    if labels.text && series.len() > 1 {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(text_error)?;
    }
    Ok(())
}

/// Plotters' errors borrow the backend; keep their message only.
fn text_error(e: impl std::fmt::Display) -> crate::report::CliError {
    e.to_string().into()
}
