//! Figures for people: each chart is drawn twice, to PNG and to SVG, with labelled axes.
//! Logarithmic axes plot log10 of the data and label the ticks with the data's values.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::Once;

/// Points above which a line or step series is drawn one pixel wide.
const DENSE_LINE: usize = 500;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`): the machines we
/// run on may have no system fonts.
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

mod png;
use png::Png;

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled file is a valid TrueType font; a failure would only lose the text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

#[derive(Clone, Copy, Debug, PartialEq)]
/// How a curve is drawn.
pub enum Style {
    /// Joined by lines.
    Line,
    /// Marks only.
    Points,
    /// A histogram drawn as steps between bin edges (points are (edge, density) pairs).
    Steps,
    /// Vertical error bars, in the colour of the curve before: points in pairs (x, low),
    /// (x, high).
    Bars,
}

#[derive(Clone, Debug)]
/// One curve of a chart.
pub struct Curve {
    /// Its legend entry.
    pub label: String,
    /// Its points (x, y).
    pub points: Vec<(f64, f64)>,
    /// How it is drawn.
    pub style: Style,
}

impl Curve {
    /// A curve.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Curve { label: label.into(), points, style }
    }
}

#[derive(Clone, Debug, Default)]
/// A chart: title, axes and curves.
pub struct Chart {
    /// Title.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The curves.
    pub curves: Vec<Curve>,
    /// Vertical marker lines at these x, with a label.
    pub markers: Vec<(f64, String)>,
    /// Limits of the x range to show (data units), if not the data's.
    pub x_range: Option<(f64, f64)>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Draw `panels` side by side into `stem.png` and `stem.svg`.
pub fn render(panels: &[Chart], stem: &Path) -> Result<(), String> {
    register_font();
    let size = (640 * panels.len() as u32, 480);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    {
        let root = Png(BitMapBackend::new(&png, size)).into_drawing_area();
        draw_all(&root, panels).map_err(|e| format!("{}: {e}", png.display()))?;
        root.present().map_err(|e| format!("{}: {e}", png.display()))?;
    }
    let root = SVGBackend::new(&svg, size).into_drawing_area();
    draw_all(&root, panels).map_err(|e| format!("{}: {e}", svg.display()))?;
    root.present().map_err(|e| format!("{}: {e}", svg.display()))
}

fn draw_all<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, panels: &[Chart]) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, chart) in areas.iter().zip(panels) {
        draw(area, chart)?;
    }
    Ok(())
}

/// A short tick label: up to four significant digits, exponent form for very large or small.
fn nice(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let text = format!("{v:.4}");
    let text = if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text };
    if text == "-0" {
        "0".into()
    } else {
        text
    }
}

/// The label of a tick at `v` on an axis spanning `span` (in log10 units when `log`): a log
/// axis over a decade or more is labelled at the powers of ten only (not at 3162.2777); ticks
/// within 1e-9 of the span from zero are zero (not 1.7e-18).
fn tick_label(v: f64, log: bool, span: f64) -> String {
    if log {
        if span < 1.0 {
            // Less than a decade: three significant digits tell the ticks apart.
            let value = 10f64.powf(v);
            let digits = (2 - value.abs().log10().floor() as i32).max(0) as usize;
            return nice(format!("{value:.digits$}").parse().unwrap_or(value));
        }
        if (v - v.round()).abs() >= 1e-6 {
            return String::new();
        }
        let exponent = v.round() as i32;
        return if (-3..=4).contains(&exponent) { nice(10f64.powi(exponent)) } else { power_of_ten(exponent) };
    }
    if v.abs() < 1e-9 * span {
        "0".into()
    } else {
        nice(v)
    }
}

/// 10ⁿ with a superscript exponent.
fn power_of_ten(exponent: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let digits: String = exponent.unsigned_abs().to_string().chars().map(|c| DIGITS[c as usize - '0' as usize]).collect();
    format!("10{}{digits}", if exponent < 0 { "⁻" } else { "" })
}

/// Decades shown below the largest value on a log y axis: a density that dives towards zero
/// (a Gamma pdf with k > 1 at A → 0) would otherwise squash the data into the top.
const LOG_DECADES_SHOWN: f64 = 6.0;

fn transform(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

/// One entry of a legend: its text, colour and whether it is drawn as marks.
struct LegendEntry {
    label: String,
    colour: RGBAColor,
    marks: bool,
}

const LEGEND_FONT: u32 = 13;
const LEGEND_ROW: u32 = 20;

fn legend_font() -> TextStyle<'static> {
    TextStyle::from(("sans-serif", LEGEND_FONT).into_font())
}

/// The legend's entries in the order of the curves, then the markers.
fn legend_entries(chart: &Chart) -> Vec<LegendEntry> {
    let curves = chart.curves.iter().enumerate().filter(|(_, c)| !c.label.is_empty()).map(|(k, c)| LegendEntry {
        label: c.label.clone(),
        colour: COLOURS[k % COLOURS.len()].to_rgba(),
        marks: c.style == Style::Points,
    });
    let markers = chart.markers.iter().map(|(_, label)| LegendEntry { label: label.clone(), colour: BLACK.mix(0.5), marks: false });
    curves.chain(markers).collect()
}

/// The width of a legend column: the widest label and its sample.
fn legend_column(widths: &[u32]) -> u32 {
    widths.iter().max().copied().unwrap_or(0) + 40
}

/// Entries per row and rows when entries of `widths` pixels share a strip `width` wide.
fn legend_layout(widths: &[u32], width: u32) -> (usize, usize) {
    let per_row = ((width.saturating_sub(20)) / legend_column(widths)).max(1) as usize;
    (per_row, widths.len().div_ceil(per_row))
}

/// The legend in a strip below the axes, so that it never hides data: a sample of each
/// curve's line or mark and its label, in columns.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    widths: &[u32],
    per_row: usize,
) -> Result<(), String> {
    let style = legend_font().pos(Pos::new(HPos::Left, VPos::Center));
    let column = legend_column(widths) as i32;
    let fail = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    for (k, entry) in entries.iter().enumerate() {
        let (x, y) = (20 + (k % per_row) as i32 * column, 4 + (k / per_row) as i32 * LEGEND_ROW as i32 + LEGEND_ROW as i32 / 2);
        if entry.marks {
            area.draw(&Circle::new((x + 9, y), 3, entry.colour.filled())).map_err(fail)?;
        } else {
            area.draw(&PathElement::new(vec![(x, y), (x + 18, y)], entry.colour.stroke_width(2))).map_err(fail)?;
        }
        area.draw(&Text::new(entry.label.clone(), (x + 24, y), style.clone())).map_err(fail)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), String> {
    let entries = legend_entries(chart);
    let area = if entries.is_empty() {
        area.clone()
    } else {
        let font = legend_font();
        let widths: Vec<u32> = entries.iter().map(|e| area.estimate_text_size(&e.label, &font).map(|s| s.0).unwrap_or(0)).collect();
        let (per_row, rows) = legend_layout(&widths, area.dim_in_pixel().0);
        let height = area.dim_in_pixel().1;
        let (plot, legend) = area.split_vertically(height.saturating_sub(rows as u32 * LEGEND_ROW + 8));
        draw_legend(&legend, &entries, &widths, per_row)?;
        plot
    };
    let area = &area;
    let points: Vec<Vec<(f64, f64)>> = chart
        .curves
        .iter()
        .map(|c| c.points.iter().filter_map(|&(x, y)| Some((transform(x, chart.log_x)?, transform(y, chart.log_y)?))).collect())
        .collect();
    let all = points.iter().flatten();
    let (mut x0, mut x1, mut y0, mut y1) = all
        .fold((f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY), |(a, b, c, d), &(x, y)| {
            (a.min(x), b.max(x), c.min(y), d.max(y))
        });
    if let Some((lo, hi)) = chart.x_range {
        if let (Some(lo), Some(hi)) = (transform(lo, chart.log_x), transform(hi, chart.log_x)) {
            (x0, x1) = (lo, hi);
        }
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if chart.log_y {
        y0 = y0.max(y1 - LOG_DECADES_SHOWN);
    }
    // Values below the axis are drawn on it rather than past the frame.
    let points: Vec<Vec<(f64, f64)>> = points.into_iter().map(|c| c.into_iter().map(|(x, y)| (x, y.max(y0))).collect()).collect();
    // A span below 1e-6 of the values is round-off (a monofractal's single f(α) point):
    // show a window of ±5 % around it instead.
    let pad = |a: f64, b: f64| {
        let scale = a.abs().max(b.abs());
        if b - a > 1e-6 * scale {
            0.05 * (b - a)
        } else if scale > 0.0 {
            0.05 * scale
        } else {
            0.5
        }
    };
    let (px, py) = (pad(x0, x1), pad(y0, y1));
    let mut ctx = ChartBuilder::on(area)
        .caption(&chart.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((x0 - px)..(x1 + px), (y0 - py)..(y1 + py))
        .map_err(|e| e.to_string())?;
    let (x_span, y_span) = (x1 - x0 + 2.0 * px, y1 - y0 + 2.0 * py);
    let tick = |log: bool, span: f64| move |v: &f64| tick_label(*v, log, span);
    ctx.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .x_label_formatter(&tick(chart.log_x, x_span))
        .y_label_formatter(&tick(chart.log_y, y_span))
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, (curve, pts)) in chart.curves.iter().zip(&points).enumerate() {
        let own = if curve.style == Style::Bars { k.saturating_sub(1) } else { k };
        let colour = COLOURS[own % COLOURS.len()];
        // plotters joins a thick polyline with spikes where it turns sharply (plotters #549): a
        // dense, jagged series (an activity record) drew spikes below zero. Those get a thin line.
        let width = if pts.len() > DENSE_LINE { 1 } else { 2 };
        match curve.style {
            Style::Line => ctx.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(width))),
            Style::Points => ctx.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled()))),
            Style::Steps => {
                let steps: Vec<(f64, f64)> = pts.windows(2).flat_map(|w| [(w[0].0, w[0].1), (w[1].0, w[0].1)]).collect();
                ctx.draw_series(LineSeries::new(steps, colour.stroke_width(width)))
            }
            Style::Bars => {
                let bars = pts.chunks_exact(2).map(|b| PathElement::new(vec![b[0], b[1]], colour.stroke_width(1)));
                ctx.draw_series(bars)
            }
        }
        .map_err(|e| e.to_string())?;
    }
    for (x, _) in &chart.markers {
        if let Some(x) = transform(*x, chart.log_x) {
            ctx.draw_series(LineSeries::new(vec![(x, y0 - py), (x, y1 + py)], BLACK.mix(0.5).stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ink of "0.0" set at `font_size` by our PNG backend (`own`) or plotters' own: the
    /// runs of inked columns (first, last) and the lowest inked row of each run.
    fn ink_of_text(own: bool, font_size: u32) -> Vec<(u32, u32, u32)> {
        register_font();
        let (width, height) = (80u32, 40u32);
        let mut buffer = vec![255u8; (width * height * 3) as usize];
        {
            let backend = BitMapBackend::with_buffer(&mut buffer, (width, height));
            let text = Text::new("0.0", (5, 5), TextStyle::from(("sans-serif", font_size).into_font()));
            if own {
                Png(backend).into_drawing_area().draw(&text).unwrap();
            } else {
                backend.into_drawing_area().draw(&text).unwrap();
            }
        }
        let inked = |x: u32, y: u32| buffer[((y * width + x) * 3) as usize] < 160;
        let mut runs: Vec<(u32, u32, u32)> = Vec::new();
        for x in 0..width {
            if let Some(bottom) = (0..height).filter(|&y| inked(x, y)).max() {
                match runs.last_mut() {
                    Some(run) if run.1 + 1 == x => *run = (run.0, x, run.2.max(bottom)),
                    _ => runs.push((x, x, bottom)),
                }
            }
        }
        runs
    }

    #[test]
    fn the_decimal_point_sits_on_the_baseline_midway_between_the_digits() {
        for size in [11, 13, 15, 20, 26] {
            let ours = ink_of_text(true, size);
            assert_eq!(ours.len(), 3, "size {size}: three glyphs apart, {ours:?}");
            let (zero, point, next) = (ours[0], ours[1], ours[2]);
            // A round glyph overshoots the baseline by up to a pixel; the point must not rise.
            assert!(point.2 + 1 >= zero.2 && zero.2 == next.2, "size {size}: bottoms {ours:?}");
            let (before, after) = (point.0 - zero.1, next.0 - point.1);
            assert!(before.abs_diff(after) <= 1, "size {size}: gaps {before} and {after} around the point");
        }
        // plotters 0.3.7 drops each glyph's left side bearing, which pulls the point onto the
        // digit before it; if that is ever fixed upstream, `Png` can go.
        let theirs = ink_of_text(false, 26);
        assert!(theirs.len() < 3 || (theirs[1].0 - theirs[0].1) + 1 < theirs[2].0 - theirs[1].1, "{theirs:?}");
    }

    #[test]
    fn legends_wrap_into_rows_below_the_axes() {
        assert_eq!(legend_layout(&[100, 100, 100], 640), (4, 1));
        assert_eq!(legend_layout(&[300, 100, 100], 640), (1, 3));
        assert_eq!(legend_layout(&[250, 100, 100, 80], 640), (2, 2));
        let chart = Chart {
            curves: vec![Curve::new("a", vec![], Style::Line), Curve::new("", vec![], Style::Points)],
            markers: vec![(1.0, "m".into())],
            ..Default::default()
        };
        let labels: Vec<String> = legend_entries(&chart).into_iter().map(|e| e.label).collect();
        assert_eq!(labels, ["a", "m"]);
    }

    #[test]
    fn log_axes_are_labelled_at_powers_of_ten() {
        assert_eq!(tick_label(3.0, true, 4.0), "1000");
        assert_eq!(tick_label(3.5, true, 4.0), "");
        assert_eq!(tick_label(-2.0, true, 4.0), "0.01");
        assert_eq!(tick_label(-5.0, true, 8.0), "10⁻⁵");
        assert_eq!(tick_label(12.0, true, 8.0), "10¹²");
        assert_eq!(tick_label(0.5, true, 0.8), "3.16");
        assert_eq!(tick_label(2.8, true, 0.3), "631");
        assert_eq!(tick_label(1.7e-18, false, 2.0), "0");
        assert_eq!(tick_label(0.25, false, 2.0), "0.25");
    }
}
