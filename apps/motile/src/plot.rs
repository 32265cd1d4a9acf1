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
    let Some(ranges) = axis_ranges(series, log_y) else {
        return Ok(false);
    };
    let text = have_font();
    // Drawn in memory, then encoded and written to a temporary name and renamed: a failed
    // write leaves no partial PNG, and its error is the file's (`cannot write FILE: …`).
    let mut pixels = vec![0_u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (WIDTH, HEIGHT)).into_drawing_area();
        draw_chart(&root, title, x_label, y_label, series, log_y, text, ranges).map_err(|e| {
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

/// Whether a point is drawn: finite, and positive on a logarithmic y axis.
fn kept(log_y: bool, &(x, y): &(f64, f64)) -> bool {
    x.is_finite() && y.is_finite() && (!log_y || y > 0.0)
}

/// The axes' ranges `(x0, x1, y0, y1)` over the points of all series that are drawn; `None`
/// if there is none. The x range is the points' (one unit wide if they share one x); on a
/// logarithmic axis y spans a factor 2 beyond the extremes, on a linear one 5 % of the span
/// beyond them (half of `max(|y|, 1)` when all points share one y).
fn axis_ranges(series: &[Series<'_>], log_y: bool) -> Option<(f64, f64, f64, f64)> {
    let mut pts = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| kept(log_y, p))
        .peekable();
    pts.peek()?;
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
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
    Some((x0, x1, y0, y1))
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
    let keep = |p: &(f64, f64)| kept(log_y, p);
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
        // One pixel wide: plotters drops near-vertical segments of wider lines (see the test
        // `steep_excursions_are_drawn`).
        let drawn = chart
            .draw_series(LineSeries::new(line, c.stroke_width(1)))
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

#[cfg(test)]
mod tests {
    use super::{COLOURS, HEIGHT, RGBColor, Series, WIDTH, axis_ranges, have_font, line_plot};

    fn series<'a>(label: &'a str, points: &'a [(f64, f64)]) -> Series<'a> {
        Series { label, points }
    }

    /// The ranges cover the drawn points of every series, with the documented margins;
    /// non-finite points (and non-positive ones on a logarithmic axis) do not count.
    #[test]
    fn ranges_cover_the_drawn_points() {
        let (a, b) = (
            [(0.0, 1.0), (2.0, 3.0)],
            [(1.0, f64::NAN), (f64::INFINITY, 9.0)],
        );
        let (x0, x1, y0, y1) = axis_ranges(&[series("a", &a), series("b", &b)], false).unwrap();
        assert_eq!((x0, x1), (0.0, 2.0));
        assert!(
            (y0 - 0.9).abs() < 1e-15 && (y1 - 3.1).abs() < 1e-15,
            "{y0} {y1}"
        );
        // The second series' points count too (the x range is both series').
        let c = [(-1.0, 2.0), (5.0, -7.0)];
        let r = axis_ranges(&[series("a", &a), series("c", &c)], false).unwrap();
        assert_eq!((r.0, r.1), (-1.0, 5.0));
        assert!(
            (r.2 + 7.5).abs() < 1e-14 && (r.3 - 3.5).abs() < 1e-14,
            "{r:?}"
        );
        // Logarithmic: -1 and 0 are left out, a factor 2 each side.
        let l = [(0.0, -1.0), (1.0, 0.0), (2.0, 1e-3), (3.0, 10.0)];
        assert_eq!(
            axis_ranges(&[series("l", &l)], true),
            Some((2.0, 3.0, 5e-4, 20.0))
        );
        // One point: one unit of x; half of max(|y|, 1) of y each side.
        assert_eq!(
            axis_ranges(&[series("p", &[(3.0, 2.0)])], false),
            Some((3.0, 4.0, 1.0, 3.0))
        );
        assert_eq!(
            axis_ranges(&[series("p", &[(3.0, -4.0), (3.0, -4.0)])], false),
            Some((3.0, 4.0, -6.0, -2.0))
        );
        assert_eq!(
            axis_ranges(&[series("p", &[(0.0, 0.25)])], false),
            Some((0.0, 1.0, -0.25, 0.75))
        );
        // Nothing to draw.
        assert_eq!(axis_ranges(&[], false), None);
        assert_eq!(axis_ranges(&[series("e", &[])], false), None);
        assert_eq!(axis_ranges(&[series("n", &[(0.0, f64::NAN)])], false), None);
        assert_eq!(
            axis_ranges(&[series("z", &[(0.0, 0.0), (1.0, -2.0)])], true),
            None
        );
        assert!(axis_ranges(&[series("z", &[(0.0, 0.0), (1.0, -2.0)])], false).is_some());
    }

    /// The RGB pixels of a PNG of the plot size, row by row from the top.
    fn decode(png: &[u8]) -> Vec<[u8; 3]> {
        let mut decoder = png::Decoder::new(std::io::Cursor::new(png));
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (WIDTH, HEIGHT));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf[..info.buffer_size()]
            .chunks_exact(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect()
    }

    fn rgb(c: RGBColor) -> [u8; 3] {
        [c.0, c.1, c.2]
    }

    /// Whether pixel `p` is colour `c` drawn over white with coverage of at least a half (lines
    /// one pixel wide are anti-aliased): `p = a·c + (1 − a)·white` to within 12 per channel for
    /// some `a` in `[0.5, 1]`, `a` read off the channel where `c` is darkest.
    fn tinted(p: [u8; 3], c: RGBColor) -> bool {
        let c = rgb(c);
        let k = (0..3).max_by_key(|&k| 255 - c[k]).unwrap();
        let a = f64::from(255 - p[k]) / f64::from(255 - c[k]);
        (0.5..=1.05).contains(&a)
            && (0..3).all(|j| {
                let want = a * f64::from(c[j]) + (1.0 - a) * 255.0;
                (f64::from(p[j]) - want).abs() <= 12.0
            })
    }

    /// Pixels of colour `c` (see [`tinted`]), as (column, row) with row 0 at the top.
    fn pixels_of(png: &[u8], c: RGBColor) -> Vec<(u32, u32)> {
        decode(png)
            .iter()
            .enumerate()
            .filter(|(_, p)| tinted(**p, c))
            .map(|(i, _)| (i as u32 % WIDTH, i as u32 / WIDTH))
            .collect()
    }

    /// Horizontal runs of at least 15 pixels of colour `c`: `(row, first column, length)`.
    fn runs_of(pixels: &[[u8; 3]], c: RGBColor) -> Vec<(u32, u32, u32)> {
        let mut runs = Vec::new();
        for (y, row) in pixels.chunks_exact(WIDTH as usize).enumerate() {
            let mut x = 0;
            while x < row.len() {
                let len = row[x..].iter().take_while(|p| **p == rgb(c)).count();
                if len >= 15 {
                    runs.push((y as u32, x as u32, len as u32));
                }
                x += len.max(1);
            }
        }
        runs
    }

    /// A drawn plot is a PNG of the documented size with each series in its colour, rising
    /// lines rising on the image, on both axes; with nothing to draw no file is written.
    #[test]
    fn plots_draw_each_series() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let up = [(0.0, 1.0), (1.0, 100.0)];
        let down = [(0.0, 50.0), (1.0, 2.0)];
        for log_y in [false, true] {
            let s = [series("up", &up), series("down", &down)];
            assert!(line_plot(&path, "title", "t", "y", &s, log_y).unwrap());
            let png = std::fs::read(&path).unwrap();
            for (colour, rising) in [(COLOURS[0], true), (COLOURS[1], false)] {
                let px = pixels_of(&png, colour);
                assert!(px.len() > 300, "log_y {log_y}: {} pixels", px.len());
                // The row at the leftmost and at the rightmost pixel of the line.
                let left = px.iter().min_by_key(|p| p.0).unwrap();
                let right = px.iter().max_by_key(|p| p.0).unwrap();
                assert!(right.0 - left.0 > WIDTH / 2, "{left:?} {right:?}");
                assert_eq!(
                    right.1 < left.1,
                    rising,
                    "log_y {log_y}: {left:?} {right:?}"
                );
            }
            assert!(pixels_of(&png, COLOURS[2]).is_empty());
        }
        std::fs::remove_file(&path).unwrap();
        let s = [series("neg", &[(0.0, -1.0), (1.0, 0.0)])];
        assert!(!line_plot(&path, "t", "t", "y", &s, true).unwrap());
        assert!(!path.exists());
    }

    /// With a font, two or more series get a legend: a box (black border) holding each
    /// series' 21-pixel mark in its colour, in order, right of the box's border and left of
    /// its label; one series gets none. Without a font there is no legend.
    #[test]
    fn legends_mark_each_series() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let (up, down) = ([(0.0, 1.0), (1.0, 100.0)], [(0.0, 50.0), (1.0, 2.0)]);
        let two = [series("up", &up), series("down", &down)];
        assert!(line_plot(&path, "title", "t", "y", &two, false).unwrap());
        let pixels = decode(&std::fs::read(&path).unwrap());
        let marks: Vec<_> = COLOURS[..2].iter().map(|&c| runs_of(&pixels, c)).collect();
        if !have_font() {
            assert!(marks.iter().all(Vec::is_empty), "{marks:?}");
            return;
        }
        let at = |x: u32, y: u32| pixels[(y * WIDTH + x) as usize];
        let dark = |p: [u8; 3]| p.iter().all(|&v| v < 100);
        for m in &marks {
            assert_eq!(m.len(), 1, "{marks:?}");
            let (row, first, len) = m[0];
            assert_eq!(len, 21, "{marks:?}");
            assert!(
                (first - 12..first).any(|x| at(x, row) == [0, 0, 0]),
                "no border left of the mark: {marks:?}"
            );
            assert!(
                (first + len..first + len + 30).any(|x| dark(at(x, row))),
                "no label right of the mark: {marks:?}"
            );
        }
        assert_eq!(marks[0][0].1, marks[1][0].1);
        assert!(marks[0][0].0 < marks[1][0].0, "{marks:?}");
        let one = [series("up", &up)];
        assert!(line_plot(&path, "title", "t", "y", &one, false).unwrap());
        let pixels = decode(&std::fs::read(&path).unwrap());
        assert_eq!(runs_of(&pixels, COLOURS[0]), []);
    }

    /// Every excursion of a dense series is drawn: 100 one-sample dips from 5·10⁻³ to
    /// 10⁻³ among 5000 points (as the early rates of a run oscillate) each cross the row
    /// half-way down. (plotters draws lines wider than one pixel as polygons and drops the
    /// near-vertical ones, plotters-rs/plotters#549: at width 2 most dips lost their sides and
    /// showed as detached dots.)
    #[test]
    fn steep_excursions_are_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let pts: Vec<(f64, f64)> = (0..5000)
            .map(|i| (i as f64 * 2e-3, if i % 50 == 25 { 1e-3 } else { 5e-3 }))
            .collect();
        assert!(line_plot(&path, "t", "t", "y", &[series("dips", &pts)], true).unwrap());
        let px = pixels_of(&std::fs::read(&path).unwrap(), COLOURS[0]);
        let (top, bottom) = (
            px.iter().map(|p| p.1).min().unwrap(),
            px.iter().map(|p| p.1).max().unwrap(),
        );
        assert!(bottom - top > 100, "{top} {bottom}");
        let middle = (top + bottom) / 2;
        let crossing: std::collections::BTreeSet<u32> =
            px.iter().filter(|p| p.1 == middle).map(|p| p.0).collect();
        // Dips 7.9 pixels apart: one or two columns each.
        assert!(crossing.len() >= 100, "{} columns", crossing.len());
        let groups = crossing
            .iter()
            .zip(crossing.iter().skip(1))
            .filter(|(a, b)| **b > **a + 1)
            .count()
            + 1;
        assert_eq!(groups, 100, "{crossing:?}");
    }
}
