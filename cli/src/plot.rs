//! PNG figures laid out like the paper's: a grid of panels, each with titled axes and units.
//!
//! Text is drawn with a bundled DejaVu Sans (plotters' `ab_glyph` backend), so a machine
//! without system fonts still renders the labels (DESIGN.md 7).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn ensure_font() {
    use std::sync::Once;
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The font is compiled in and known to parse; a failure would only lose the text.
        let _ = register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve of a panel.
pub struct Series<'a> {
    pub label: String,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub color: RGBColor,
}

/// One panel: axes with labels (units in the label, as in the paper's figures).
pub struct Panel<'a> {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series<'a>>,
    /// Horizontal reference lines (value, label), e.g. T_set.
    pub hlines: Vec<(f64, String)>,
    /// Fixed x range; otherwise the data's.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; otherwise the data's, padded.
    pub y_range: Option<(f64, f64)>,
}

impl<'a> Panel<'a> {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            hlines: Vec::new(),
            x_range: None,
            y_range: None,
        }
    }
    pub fn series(mut self, label: &str, x: &'a [f64], y: &'a [f64], color: RGBColor) -> Self {
        self.series.push(Series {
            label: label.into(),
            x,
            y,
            color,
        });
        self
    }
    pub fn hline(mut self, value: f64, label: &str) -> Self {
        self.hlines.push((value, label.into()));
        self
    }
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }
}

/// The paper's two colours: blue for the first run, orange for the second.
pub const BLUE: RGBColor = RGBColor(0, 114, 189);
pub const ORANGE: RGBColor = RGBColor(217, 83, 25);
pub const GREEN: RGBColor = RGBColor(119, 172, 48);
pub const GREY: RGBColor = RGBColor(90, 90, 90);

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Draws `panels` in a grid of `columns` into a PNG of `width` x `height` pixels.
pub fn draw(
    path: &Path,
    title: &str,
    panels: &[Panel],
    columns: usize,
    (width, height): (u32, u32),
) -> Result<(), Box<dyn std::error::Error>> {
    ensure_font();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let rows = panels.len().div_ceil(columns.max(1));
    let areas = root.split_evenly((rows, columns.max(1)));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (x0, x1) = panel
            .x_range
            .or_else(|| finite_range(panel.series.iter().flat_map(|s| s.x.iter().copied())))
            .unwrap_or((0.0, 1.0));
        let inside = |x: f64| x >= x0 && x <= x1;
        let (y0, y1) = panel.y_range.unwrap_or_else(|| {
            let (lo, hi) = finite_range(
                panel
                    .series
                    .iter()
                    .flat_map(|s| {
                        s.x.iter()
                            .zip(s.y)
                            .filter(|(x, _)| inside(**x))
                            .map(|(_, y)| *y)
                    })
                    .chain(panel.hlines.iter().map(|h| h.0)),
            )
            .unwrap_or((0.0, 1.0));
            let pad = ((hi - lo) * 0.05).max(1e-9);
            (lo - pad, hi + pad)
        });
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 17))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(62)
            .build_cartesian_2d(x0..x1.max(x0 + 1e-12), y0..y1.max(y0 + 1e-12))?;
        chart
            .configure_mesh()
            .x_desc(panel.x_label.as_str())
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (value, label) in &panel.hlines {
            chart
                .draw_series(LineSeries::new(
                    [(x0, *value), (x1, *value)],
                    GREY.stroke_width(1),
                ))?
                .label(label.as_str())
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], GREY));
        }
        for s in &panel.series {
            let color = s.color;
            // Width 1: plotters draws wider lines as polygons with miter joins, which spike far
            // outside the axes on the zig-zags of a spiking signal.
            chart
                .draw_series(LineSeries::new(
                    s.x.iter()
                        .copied()
                        .zip(s.y.iter().copied())
                        .filter(|(x, y)| y.is_finite() && inside(*x) && *y >= y0 && *y <= y1),
                    color.stroke_width(1),
                ))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], color.stroke_width(2))
                });
        }
        if panel.series.len() + panel.hlines.len() > 1 {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .label_font(("sans-serif", 13))
                .draw()?;
        }
    }
    root.present()?;
    Ok(())
}
