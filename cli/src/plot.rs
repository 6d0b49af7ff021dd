//! Figures laid out like the paper's: a grid of panels, each with titled axes and units,
//! written as PNG and as SVG beside it (for papers and slides).
//!
//! A figure is described by a [`Figure`] (data and labels), laid out by the pure function
//! [`layout::layout`] (every pixel position: panel and plot rectangles,
//! ticks, tick labels, legend box, the plotted polylines) and then only painted here. The
//! tests check the layout that is painted (cli/tests/figures.rs).
//!
//! Text is drawn with a bundled DejaVu Sans (plotters' `ab_glyph` backend), so a machine
//! without system fonts still renders the labels (DESIGN.md 7); the SVG names `sans-serif`.

use std::borrow::Cow;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle, FontTransform};

use crate::layout::{self, FigureLayout, LineStyle, TextBox};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

pub(crate) fn ensure_font() {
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
    pub x: Cow<'a, [f64]>,
    pub y: Cow<'a, [f64]>,
    pub color: RGBColor,
    /// Drawn pale, behind the other curves (the raw signal behind its mean).
    pub faint: bool,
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
    pub fn series(
        mut self,
        label: &str,
        x: impl Into<Cow<'a, [f64]>>,
        y: impl Into<Cow<'a, [f64]>>,
        color: RGBColor,
    ) -> Self {
        self.series.push(Series {
            label: label.into(),
            x: x.into(),
            y: y.into(),
            color,
            faint: false,
        });
        self
    }
    /// A pale curve behind the others.
    pub fn faint(
        mut self,
        label: &str,
        x: impl Into<Cow<'a, [f64]>>,
        y: impl Into<Cow<'a, [f64]>>,
        color: RGBColor,
    ) -> Self {
        self = self.series(label, x, y, color);
        if let Some(s) = self.series.last_mut() {
            s.faint = true;
        }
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

/// A figure: a title over a grid of panels, `columns` wide, `size` pixels.
pub struct Figure<'a> {
    pub title: String,
    pub panels: Vec<Panel<'a>>,
    pub columns: usize,
    pub size: (u32, u32),
}

/// The paper's two colours: blue for the first run, orange for the second.
pub const BLUE: RGBColor = RGBColor(0, 114, 189);
pub const ORANGE: RGBColor = RGBColor(217, 83, 25);
pub const GREEN: RGBColor = RGBColor(119, 172, 48);
pub const GREY: RGBColor = RGBColor(90, 90, 90);
const GRID: RGBColor = RGBColor(228, 228, 228);
const FRAME: RGBColor = RGBColor(60, 60, 60);
const LEGEND_BORDER: RGBColor = RGBColor(190, 190, 190);

/// Lays `figure` out and writes `<stem>.png` and `<stem>.svg` into `dir`.
pub fn save(dir: &Path, stem: &str, figure: &Figure) -> Result<(), Box<dyn std::error::Error>> {
    let layout = layout::layout(figure);
    let png = dir.join(format!("{stem}.png"));
    render(
        BitMapBackend::new(&png, figure.size).into_drawing_area(),
        &layout,
    )
    .map_err(|e| format!("{}: {e}", png.display()))?;
    let svg = dir.join(format!("{stem}.svg"));
    render(
        SVGBackend::new(&svg, figure.size).into_drawing_area(),
        &layout,
    )
    .map_err(|e| format!("{}: {e}", svg.display()))?;
    Ok(())
}

fn px((x, y): (f64, f64)) -> (i32, i32) {
    (x.round() as i32, y.round() as i32)
}

fn text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    t: &TextBox,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (pos, font) = if t.rotated {
        // Rotate270 turns the text's (x, y) into (y, -x): it runs upwards from its anchor.
        let pos = (t.rect.x0 + layout::ASCENT * t.size, t.rect.y1);
        let font = ("sans-serif", t.size)
            .into_font()
            .transform(FontTransform::Rotate270);
        (pos, font)
    } else {
        let pos = (t.rect.x0, t.rect.y0 + layout::ASCENT * t.size);
        (pos, ("sans-serif", t.size).into_font())
    };
    root.draw(&Text::new(t.text.as_str(), px(pos), font.color(&BLACK)))
}

/// Paints a laid-out figure (every position comes from the layout).
pub fn render<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    layout: &FigureLayout,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    ensure_font();
    root.fill(&WHITE)?;
    text(&root, &layout.title)?;
    for p in &layout.panels {
        let r = p.plot;
        text(&root, &p.title)?;
        for t in &p.x.ticks {
            root.draw(&PathElement::new(
                [px((t.pixel, r.y0)), px((t.pixel, r.y1))],
                GRID,
            ))?;
        }
        for t in &p.y.ticks {
            root.draw(&PathElement::new(
                [px((r.x0, t.pixel)), px((r.x1, t.pixel))],
                GRID,
            ))?;
        }
        for trace in &p.traces {
            let width = match trace.style {
                LineStyle::Dashed => 2,
                _ => 1,
            };
            let style = trace.color.stroke_width(width);
            for piece in &trace.pieces {
                if trace.style == LineStyle::Dashed {
                    // Each dash on its own: a wide polyline is a polygon with miter joins.
                    for w in piece.windows(2) {
                        root.draw(&PathElement::new([px(w[0]), px(w[1])], style))?;
                    }
                } else {
                    // Width 1: plotters draws wider lines as polygons with miter joins, which
                    // spike far outside the axes on the zig-zags of a spiking signal.
                    root.draw(&PathElement::new(
                        piece.iter().copied().map(px).collect::<Vec<_>>(),
                        style,
                    ))?;
                }
            }
        }
        root.draw(&Rectangle::new(
            [px((r.x0, r.y0)), px((r.x1, r.y1))],
            FRAME.stroke_width(1),
        ))?;
        for t in &p.x.ticks {
            root.draw(&PathElement::new(
                [px((t.pixel, r.y1)), px((t.pixel, r.y1 + layout::TICK_LEN))],
                FRAME,
            ))?;
            text(&root, &t.label)?;
        }
        for t in &p.y.ticks {
            root.draw(&PathElement::new(
                [px((r.x0 - layout::TICK_LEN, t.pixel)), px((r.x0, t.pixel))],
                FRAME,
            ))?;
            text(&root, &t.label)?;
        }
        text(&root, &p.x_desc)?;
        text(&root, &p.y_desc)?;
        if let Some(legend) = &p.legend {
            let b = legend.rect;
            root.draw(&Rectangle::new(
                [px((b.x0, b.y0)), px((b.x1, b.y1))],
                WHITE.filled(),
            ))?;
            root.draw(&Rectangle::new(
                [px((b.x0, b.y0)), px((b.x1, b.y1))],
                LEGEND_BORDER,
            ))?;
            for e in &legend.entries {
                let ((x0, y), x1) = (e.sample.0, e.sample.1 .0);
                let style = e.color.stroke_width(match e.style {
                    LineStyle::Reference => 1,
                    _ => 2,
                });
                if e.style == LineStyle::Dashed {
                    let third = (x1 - x0) / 3.0;
                    for (a, b) in [(x0, x0 + third), (x1 - third, x1)] {
                        root.draw(&PathElement::new([px((a, y)), px((b, y))], style))?;
                    }
                } else {
                    root.draw(&PathElement::new([px((x0, y)), px((x1, y))], style))?;
                }
                text(&root, &e.text)?;
            }
        }
    }
    root.present()?;
    Ok(())
}
