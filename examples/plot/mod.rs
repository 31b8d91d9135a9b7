//! Figures as data — panels of labelled curves — drawn to SVG and PNG by one function, shared
//! by the examples that plot (`seed_figures`, `two_contacts`). Curves are clipped to their
//! panel, so chatter off the scale does not smear along the border.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::path::Path;

/// The examples' result type.
pub type Res<T> = Result<T, Box<dyn Error>>;

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` (no system fonts needed).
pub fn register_font() -> Res<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
        .map_err(|_| "the embedded DejaVu font did not load".into())
}

/// A labelled polyline.
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
}

/// One chart: title, axis labels, curves, and optional fixed ranges (else the data's).
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Optional fixed x range.
    pub x_range: Option<(f64, f64)>,
    /// Optional fixed y range.
    pub y_range: Option<(f64, f64)>,
}

/// Panels on a grid, written as `name.svg` and `name.png`.
pub struct Figure {
    pub name: String,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<Panel>,
}

/// Colour of the forward-Euler curves.
pub const EULER: RGBColor = RGBColor(214, 39, 40);
/// Colour of the engine's curves.
pub const ENGINE: RGBColor = RGBColor(31, 119, 180);
/// Colour of the seed algorithm's curves.
pub const SEED: RGBColor = RGBColor(44, 160, 44);
/// Colour of guides (surfaces, references).
pub const GUIDE: RGBColor = RGBColor(120, 120, 120);

/// A curve.
pub fn curve(label: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Curve {
    Curve {
        label: label.to_string(),
        points,
        color,
    }
}

/// A panel with ranges from the data.
pub fn panel(title: &str, x: &str, y: &str, curves: Vec<Curve>) -> Panel {
    Panel {
        title: title.to_string(),
        x_label: x.to_string(),
        y_label: y.to_string(),
        curves,
        x_range: None,
        y_range: None,
    }
}

/// The range of the finite `values`, widened by 5 % of its width on each side.
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let pad = ((hi - lo) * 0.05).max(1e-12);
    (lo - pad, hi + pad)
}

/// Clips a polyline to the rectangle `(x0, x1, y0, y1)` (Liang–Barsky per segment): the
/// pieces that lie inside, cut exactly at the border, so no line leaves its panel.
pub fn clip(points: &[(f64, f64)], (x0, x1, y0, y1): (f64, f64, f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let ((ax, ay), (bx, by)) = (w[0], w[1]);
        let (dx, dy) = (bx - ax, by - ay);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [(-dx, ax - x0), (dx, x1 - ax), (-dy, ay - y0), (dy, y1 - ay)] {
            if p == 0.0 {
                visible &= q >= 0.0;
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        if !visible || t0 > t1 {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let start = (ax + t0 * dx, ay + t0 * dy);
        let end = (ax + t1 * dx, ay + t1 * dy);
        if current.last() != Some(&start) {
            if current.len() > 1 {
                pieces.push(std::mem::take(&mut current));
            }
            current = vec![start];
        }
        current.push(end);
        if t1 < 1.0 {
            pieces.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Res<()>
where
    DB::ErrorType: 'static,
{
    let (x0, x1) = p
        .x_range
        .unwrap_or_else(|| bounds(p.curves.iter().flat_map(|c| c.points.iter().map(|q| q.0))));
    let (y0, y1) = p
        .y_range
        .unwrap_or_else(|| bounds(p.curves.iter().flat_map(|c| c.points.iter().map(|q| q.1))));
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    for c in &p.curves {
        let color = c.color;
        let pieces = clip(&c.points, (x0, x1, y0, y1));
        for (k, piece) in pieces.into_iter().enumerate() {
            // Width 1: wider polylines get long miter spikes at the acute corners of chatter.
            let series = chart.draw_series(LineSeries::new(piece, color.stroke_width(1)))?;
            if k == 0 {
                series.label(c.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
                });
            }
        }
    }
    chart
        .configure_series_labels()
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, fig: &Figure) -> Res<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    for (area, p) in root
        .split_evenly((fig.rows, fig.cols))
        .iter()
        .zip(&fig.panels)
    {
        draw_panel(area, p)?;
    }
    root.present()?;
    Ok(())
}

/// Writes `fig` as `dir/name.svg` and `dir/name.png`.
pub fn render(dir: &Path, fig: &Figure) -> Res<()> {
    let size = (560 * fig.cols as u32, 380 * fig.rows as u32);
    let svg = dir.join(format!("{}.svg", fig.name));
    draw(SVGBackend::new(&svg, size).into_drawing_area(), fig)?;
    let png = dir.join(format!("{}.png", fig.name));
    draw(BitMapBackend::new(&png, size).into_drawing_area(), fig)?;
    println!("wrote {}", svg.display());
    Ok(())
}
