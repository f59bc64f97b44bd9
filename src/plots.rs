//! Figures for people: each chart is drawn twice, to PNG and to SVG, with labelled axes.
//! Logarithmic axes plot log10 of the data and label the ticks with the data's values.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/LICENSE-DejaVu.txt`): the machines we
/// run on may have no system fonts.
static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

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
        let root = BitMapBackend::new(&png, size).into_drawing_area();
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
            return nice(10f64.powf(v));
        }
        return if (v - v.round()).abs() < 1e-6 { nice(10f64.powf(v.round())) } else { String::new() };
    }
    if v.abs() < 1e-9 * span {
        "0".into()
    } else {
        nice(v)
    }
}

fn transform(v: f64, log: bool) -> Option<f64> {
    if log {
        (v > 0.0).then(|| v.log10())
    } else {
        v.is_finite().then_some(v)
    }
}

fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, chart: &Chart) -> Result<(), String> {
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
        let colour = COLOURS[k % COLOURS.len()];
        let series = match curve.style {
            Style::Line => ctx.draw_series(LineSeries::new(pts.clone(), colour.stroke_width(2))),
            Style::Points => ctx.draw_series(pts.iter().map(|&p| Circle::new(p, 3, colour.filled()))),
            Style::Steps => {
                let steps: Vec<(f64, f64)> = pts.windows(2).flat_map(|w| [(w[0].0, w[0].1), (w[1].0, w[0].1)]).collect();
                ctx.draw_series(LineSeries::new(steps, colour.stroke_width(2)))
            }
        }
        .map_err(|e| e.to_string())?;
        if !curve.label.is_empty() {
            series.label(curve.label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
        }
    }
    for (x, label) in &chart.markers {
        if let Some(x) = transform(*x, chart.log_x) {
            ctx.draw_series(LineSeries::new(vec![(x, y0 - py), (x, y1 + py)], BLACK.mix(0.5).stroke_width(1)))
                .map_err(|e| e.to_string())?
                .label(label.clone())
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.5)));
        }
    }
    if chart.curves.iter().any(|c| !c.label.is_empty()) || !chart.markers.is_empty() {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK.mix(0.3))
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axes_are_labelled_at_powers_of_ten() {
        assert_eq!(tick_label(3.0, true, 4.0), "1000");
        assert_eq!(tick_label(3.5, true, 4.0), "");
        assert_eq!(tick_label(-2.0, true, 4.0), "0.01");
        assert_eq!(tick_label(0.5, true, 0.8), "3.1623");
        assert_eq!(tick_label(1.7e-18, false, 2.0), "0");
        assert_eq!(tick_label(0.25, false, 2.0), "0.25");
    }
}
