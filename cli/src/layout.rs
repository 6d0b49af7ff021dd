//! The layout of a figure, computed once and used both to paint it ([`crate::plot::render`])
//! and to check it (cli/tests/figures.rs): panel and plot rectangles, ticks and their labels,
//! the legend box and the plotted polylines, all in pixels (origin top left, y down).
//!
//! - Ticks: a step of 1, 2 or 5 times a power of ten giving about one tick per 90 px (x) or
//!   50 px (y) (or down to 70 % of that), widened until the x labels keep 12 px apart;
//!   labels carry the fewest decimals that write every tick exactly ("0", "100", not
//!   "100.0"; "0.05" where the step is 0.05), with a true minus sign and never "-0". The
//!   plot area leaves room on the right for half the last x label, so it is never clipped.
//! - Legend: tried in the four corners of the plot area; the corner whose box (plus a margin)
//!   covers the fewest pixels of the plotted polylines wins, if that is none. Otherwise the y
//!   range gets headroom at the top, exactly the legend's height, and the corners are tried
//!   again; if that fails too, the legend goes outside, right of the plot area.
//! - A curve lying (almost) wholly under the curves drawn after it is drawn dashed on top of
//!   them, and its legend entry says it coincides.
//! - Polylines are thinned to at most four points (first, lowest, highest, last) per pixel
//!   column run, which paints the same pixels and keeps the SVG small.

use crate::plot::{Figure, Panel, GREY};
use plotters::style::{IntoFont, RGBColor};

pub const TITLE_SIZE: f64 = 22.0;
pub const PANEL_TITLE_SIZE: f64 = 17.0;
pub const TICK_SIZE: f64 = 13.0;
pub const DESC_SIZE: f64 = 14.0;
pub const LEGEND_SIZE: f64 = 13.0;
pub const TICK_LEN: f64 = 4.0;
/// Ink of a line of text, in units of the font size: from the top of the capitals to the
/// bottom of the descenders (DejaVu Sans as plotters' ab_glyph backend places it: the glyphs
/// are drawn from `ASCENT` above the anchor).
pub const TEXT_HEIGHT: f64 = 0.87;
pub const ASCENT: f64 = 0.15;
/// Legend: sample line length, gaps, padding, distance from the axes.
const SAMPLE: f64 = 22.0;
const PAD: f64 = 6.0;
const INSET: f64 = 8.0;
/// Pixels around a legend box that must be free of data too.
pub const CLEARANCE: f64 = 2.0;
/// A curve of which this fraction of pixels lies under later curves counts as hidden.
const HIDDEN: f64 = 0.9;

/// A rectangle in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn new(x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        Self { x0, y0, x1, y1 }
    }
    pub fn w(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn h(&self) -> f64 {
        self.y1 - self.y0
    }
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
    pub fn intersects(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    pub fn within(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }
    pub fn inflate(&self, d: f64) -> Rect {
        Rect::new(self.x0 - d, self.y0 - d, self.x1 + d, self.y1 + d)
    }
    /// Whether the segment a-b passes through the rectangle (Liang-Barsky clipping).
    pub fn hit_by_segment(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-dx, a.0 - self.x0),
            (dx, self.x1 - a.0),
            (-dy, a.1 - self.y0),
            (dy, self.y1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else {
                let r = q / p;
                if p < 0.0 {
                    t0 = t0.max(r);
                } else {
                    t1 = t1.min(r);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }
}

/// A line of text and the box its ink occupies.
#[derive(Debug, Clone, PartialEq)]
pub struct TextBox {
    pub text: String,
    pub size: f64,
    pub rect: Rect,
    /// Read bottom to top (the y axis label).
    pub rotated: bool,
}

/// Width and height (pixels) of the ink of `text` at `size`, measured with the bundled font.
pub fn text_size(text: &str, size: f64) -> (f64, f64) {
    crate::plot::ensure_font();
    let w = ("sans-serif", size)
        .into_font()
        .layout_box(text)
        .map(|((x0, _), (x1, _))| f64::from(x1 - x0))
        .unwrap_or(0.62 * size * text.chars().count() as f64);
    (w, (TEXT_HEIGHT * size).ceil())
}

fn text_at(text: &str, size: f64, (x, y): (f64, f64)) -> TextBox {
    let (w, h) = text_size(text, size);
    TextBox {
        text: text.to_string(),
        size,
        rect: Rect::new(x, y, x + w, y + h),
        rotated: false,
    }
}

/// One tick of an axis: its value, its pixel on the axis, its label.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    pub value: f64,
    pub pixel: f64,
    pub label: TextBox,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub step: f64,
    pub ticks: Vec<Tick>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    Solid,
    /// The raw signal behind its mean.
    Faint,
    /// A curve hidden under later ones, redrawn on top.
    Dashed,
    /// A horizontal reference line.
    Reference,
}

/// A plotted curve in pixels: polylines (split where the data leaves the axes), drawn in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub color: RGBColor,
    pub style: LineStyle,
    pub pieces: Vec<Vec<(f64, f64)>>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct LegendEntry {
    /// The sample line, from (x0, y) to (x1, y).
    pub sample: ((f64, f64), (f64, f64)),
    pub color: RGBColor,
    pub style: LineStyle,
    pub text: TextBox,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    TopRight,
    TopLeft,
    BottomRight,
    BottomLeft,
    /// Right of the plot area.
    Outside,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    pub rect: Rect,
    pub placement: Placement,
    pub entries: Vec<LegendEntry>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PanelLayout {
    /// The panel's share of the figure.
    pub outer: Rect,
    /// The plot area (inside the axes).
    pub plot: Rect,
    pub title: TextBox,
    pub x_desc: TextBox,
    pub y_desc: TextBox,
    pub x: Axis,
    pub y: Axis,
    /// In drawing order: reference lines, faint curves, curves, hidden curves (dashed).
    pub traces: Vec<Trace>,
    pub legend: Option<Legend>,
}

impl PanelLayout {
    /// The pixel of data point (x, y), if it lies inside the axes' ranges.
    pub fn to_pixel(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let inside = |v: f64, a: &Axis| v.is_finite() && v >= a.lo && v <= a.hi;
        (inside(x, &self.x) && inside(y, &self.y)).then(|| {
            (
                self.plot.x0 + (x - self.x.lo) / (self.x.hi - self.x.lo) * self.plot.w(),
                self.plot.y1 - (y - self.y.lo) / (self.y.hi - self.y.lo) * self.plot.h(),
            )
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct FigureLayout {
    pub size: (u32, u32),
    pub title: TextBox,
    pub panels: Vec<PanelLayout>,
}

/// The layout of `figure`.
pub fn layout(figure: &Figure) -> FigureLayout {
    let (w, h) = (f64::from(figure.size.0), f64::from(figure.size.1));
    let (tw, th) = text_size(&figure.title, TITLE_SIZE);
    let title = text_at(&figure.title, TITLE_SIZE, ((w - tw) / 2.0, 8.0));
    let top = 8.0 + th + 6.0;
    let columns = figure.columns.max(1);
    let rows = figure.panels.len().div_ceil(columns).max(1);
    let (cw, ch) = (w / columns as f64, (h - top) / rows as f64);
    let panels = figure
        .panels
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (r, c) = ((i / columns) as f64, (i % columns) as f64);
            let outer = Rect::new(c * cw, top + r * ch, (c + 1.0) * cw, top + (r + 1.0) * ch);
            layout_panel(p, outer)
        })
        .collect();
    FigureLayout {
        size: figure.size,
        title,
        panels,
    }
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// The data ranges of a panel: x as given or the data's, y the data's inside that x range
/// (with the reference lines), padded by 5 %.
fn data_ranges(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let (x0, x1) = panel
        .x_range
        .or_else(|| finite_range(panel.series.iter().flat_map(|s| s.x.iter().copied())))
        .unwrap_or((0.0, 1.0));
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let y = panel.y_range.unwrap_or_else(|| {
        let (lo, hi) = finite_range(
            panel
                .series
                .iter()
                .flat_map(|s| {
                    s.x.iter()
                        .zip(s.y.iter())
                        .filter(|(x, _)| **x >= x0 && **x <= x1)
                        .map(|(_, y)| *y)
                })
                .chain(panel.hlines.iter().map(|h| h.0)),
        )
        .unwrap_or((0.0, 1.0));
        let pad = ((hi - lo) * 0.05).max(1e-9 * hi.abs().max(1.0));
        (lo - pad, hi + pad)
    });
    ((x0, x1), y)
}

/// The step of 1, 2 or 5 times a power of ten at or above `raw`; `bigger` steps up from there.
fn nice_step(raw: f64, bigger: usize) -> f64 {
    let mag = 10f64.powf(raw.log10().floor());
    let steps = [1.0, 2.0, 5.0];
    let mut k = steps
        .iter()
        .position(|m| m * mag >= raw * (1.0 - 1e-9))
        .map_or(3, |k| k);
    k += bigger;
    steps[k % 3] * mag * 10f64.powi((k / 3) as i32)
}

/// The multiples of `step` in [lo, hi].
pub fn tick_values(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Tick labels with the fewest decimals that write every value exactly (to 1e-6 of the
/// step) and tell them apart; a minus sign (U+2212) for negatives, never "-0".
pub fn format_ticks(values: &[f64]) -> Vec<String> {
    let step = values
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    let tol = if step.is_finite() {
        step * 1e-6
    } else {
        values.first().map_or(0.0, |v| v.abs() * 1e-9)
    };
    let write = |v: f64, d: usize| {
        let s = format!("{v:.d$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
            Some(rest) => format!("\u{2212}{rest}"),
            None => s,
        }
    };
    for d in 0..=12 {
        let labels: Vec<String> = values.iter().map(|v| write(*v, d)).collect();
        let exact = values.iter().all(|v| {
            let r = format!("{v:.d$}").parse::<f64>().unwrap_or(f64::NAN);
            (r - v).abs() <= tol
        });
        let distinct = labels.windows(2).all(|w| w[0] != w[1]);
        if exact && distinct {
            return labels;
        }
    }
    values.iter().map(|v| write(*v, 12)).collect()
}

/// The ticks of an axis spanning `length` pixels; `horizontal` for the x axis.
fn axis(lo: f64, hi: f64, length: f64, horizontal: bool) -> (f64, Vec<f64>, Vec<String>) {
    let per_tick = if horizontal { 90.0 } else { 50.0 };
    let target = (length / per_tick).floor().max(2.0);
    for bigger in 0..12 {
        // A nice step down to 70 % of the target spacing is taken (10 rather than 20 for 12.5).
        let step = nice_step(0.7 * (hi - lo) / target, bigger);
        let values = tick_values(lo, hi, step);
        let labels = format_ticks(&values);
        if !horizontal {
            return (step, values, labels);
        }
        // x labels centred on their ticks must keep 12 px apart.
        let px_per_tick = step / (hi - lo) * length;
        let widest = labels
            .iter()
            .map(|l| text_size(l, TICK_SIZE).0)
            .fold(0.0, f64::max);
        if widest + 12.0 <= px_per_tick || values.len() <= 2 {
            return (step, values, labels);
        }
    }
    (hi - lo, vec![lo, hi], format_ticks(&[lo, hi]))
}

/// The axes of a panel in `outer`, with `right_reserve` pixels kept free right of the plot.
struct Axes {
    plot: Rect,
    x: Axis,
    y: Axis,
    title: TextBox,
    x_desc: TextBox,
    y_desc: TextBox,
}

fn axes(
    panel: &Panel,
    outer: Rect,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    right_reserve: f64,
) -> Axes {
    let (_, title_h) = text_size(&panel.title, PANEL_TITLE_SIZE);
    let (_, tick_h) = text_size("0", TICK_SIZE);
    let (desc_w, desc_h) = text_size(&panel.x_label, DESC_SIZE);
    let (ydesc_w, ydesc_h) = text_size(&panel.y_label, DESC_SIZE);
    let top = outer.y0 + 6.0 + title_h + 8.0;
    let bottom = outer.y1 - 8.0 - desc_h - 6.0 - tick_h - TICK_LEN - 3.0;
    // The y labels' width depends on the ticks, the ticks on the plot height only.
    let (y_step, y_values, y_labels) = axis(y0, y1, bottom - top, false);
    let y_label_w = y_labels
        .iter()
        .map(|l| text_size(l, TICK_SIZE).0)
        .fold(0.0, f64::max);
    let left = outer.x0 + 10.0 + ydesc_h + 8.0 + y_label_w + TICK_LEN + 4.0;
    // Room for half the last x label: computed with the widest label the axis might carry.
    let mut right = outer.x1 - 12.0 - right_reserve;
    let mut x_axis = axis(x0, x1, right - left, true);
    for _ in 0..3 {
        let last_w = x_axis.2.last().map_or(0.0, |l| text_size(l, TICK_SIZE).0);
        let last_px =
            left + (x_axis.1.last().copied().unwrap_or(x1) - x0) / (x1 - x0) * (right - left);
        let overflow = last_px + last_w / 2.0 - (outer.x1 - 4.0 - right_reserve);
        if overflow <= 0.0 {
            break;
        }
        right -= overflow;
        x_axis = axis(x0, x1, right - left, true);
    }
    let plot = Rect::new(left, top, right, bottom);
    let x_pixel = |v: f64| plot.x0 + (v - x0) / (x1 - x0) * plot.w();
    let y_pixel = |v: f64| plot.y1 - (v - y0) / (y1 - y0) * plot.h();
    let x_ticks = x_axis
        .1
        .iter()
        .zip(&x_axis.2)
        .map(|(v, l)| {
            let p = x_pixel(*v);
            let (w, _) = text_size(l, TICK_SIZE);
            Tick {
                value: *v,
                pixel: p,
                label: text_at(l, TICK_SIZE, (p - w / 2.0, plot.y1 + TICK_LEN + 3.0)),
            }
        })
        .collect();
    let y_ticks = y_values
        .iter()
        .zip(&y_labels)
        .map(|(v, l)| {
            let p = y_pixel(*v);
            let (w, h) = text_size(l, TICK_SIZE);
            Tick {
                value: *v,
                pixel: p,
                label: text_at(l, TICK_SIZE, (plot.x0 - TICK_LEN - 4.0 - w, p - h / 2.0)),
            }
        })
        .collect();
    let (title_w, _) = text_size(&panel.title, PANEL_TITLE_SIZE);
    let title = text_at(
        &panel.title,
        PANEL_TITLE_SIZE,
        (plot.x0 + (plot.w() - title_w) / 2.0, outer.y0 + 6.0),
    );
    let x_desc = text_at(
        &panel.x_label,
        DESC_SIZE,
        (plot.x0 + (plot.w() - desc_w) / 2.0, outer.y1 - 8.0 - desc_h),
    );
    let yc = (plot.y0 + plot.y1) / 2.0;
    let y_desc = TextBox {
        text: panel.y_label.clone(),
        size: DESC_SIZE,
        rect: Rect::new(
            outer.x0 + 10.0,
            yc - ydesc_w / 2.0,
            outer.x0 + 10.0 + ydesc_h,
            yc + ydesc_w / 2.0,
        ),
        rotated: true,
    };
    Axes {
        plot,
        x: Axis {
            lo: x0,
            hi: x1,
            step: x_axis.0,
            ticks: x_ticks,
        },
        y: Axis {
            lo: y0,
            hi: y1,
            step: y_step,
            ticks: y_ticks,
        },
        title,
        x_desc,
        y_desc,
    }
}

/// The polyline of a series in pixels: split where points leave the axes, thinned to the
/// first, lowest, highest and last point of each run of points in one pixel column.
fn polyline(
    xs: &[f64],
    ys: &[f64],
    map: impl Fn(f64, f64) -> Option<(f64, f64)>,
) -> Vec<Vec<(f64, f64)>> {
    let mut pieces = Vec::new();
    let mut piece: Vec<(f64, f64)> = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let flush = |run: &mut Vec<(f64, f64)>, piece: &mut Vec<(f64, f64)>| {
        if run.is_empty() {
            return;
        }
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in run.iter().enumerate() {
            if p.1 < run[lo].1 {
                lo = i;
            }
            if p.1 > run[hi].1 {
                hi = i;
            }
        }
        let mut keep = vec![0, lo, hi, run.len() - 1];
        keep.sort_unstable();
        keep.dedup();
        piece.extend(keep.into_iter().map(|i| run[i]));
        run.clear();
    };
    for (x, y) in xs.iter().zip(ys) {
        match map(*x, *y) {
            Some(p) => {
                if run.last().is_some_and(|q| q.0.floor() != p.0.floor()) {
                    flush(&mut run, &mut piece);
                }
                run.push(p);
            }
            None => {
                flush(&mut run, &mut piece);
                if !piece.is_empty() {
                    pieces.push(std::mem::take(&mut piece));
                }
            }
        }
    }
    flush(&mut run, &mut piece);
    if !piece.is_empty() {
        pieces.push(piece);
    }
    pieces
}

/// Pixels of the plot area that the polylines pass through.
struct Raster {
    x0: f64,
    y0: f64,
    w: usize,
    h: usize,
    on: Vec<bool>,
}

impl Raster {
    fn new(plot: &Rect) -> Self {
        let (w, h) = (plot.w().ceil() as usize + 1, plot.h().ceil() as usize + 1);
        Self {
            x0: plot.x0,
            y0: plot.y0,
            w,
            h,
            on: vec![false; w * h],
        }
    }
    fn index(&self, (x, y): (f64, f64)) -> Option<usize> {
        let (i, j) = ((x - self.x0).round(), (y - self.y0).round());
        (i >= 0.0 && j >= 0.0 && (i as usize) < self.w && (j as usize) < self.h)
            .then(|| j as usize * self.w + i as usize)
    }
    fn trace(&mut self, pieces: &[Vec<(f64, f64)>]) {
        for piece in pieces {
            if let [p] = piece.as_slice() {
                if let Some(k) = self.index(*p) {
                    self.on[k] = true;
                }
            }
            for s in piece.windows(2) {
                let (a, b) = (s[0], s[1]);
                let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2.0)
                    .ceil()
                    .max(1.0) as usize;
                for k in 0..=n {
                    let t = k as f64 / n as f64;
                    if let Some(i) = self.index((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))) {
                        self.on[i] = true;
                    }
                }
            }
        }
    }
    fn count(&self, r: &Rect) -> usize {
        let area = Rect::new(
            self.x0,
            self.y0,
            self.x0 + self.w as f64,
            self.y0 + self.h as f64,
        );
        if !r.intersects(&area) {
            return 0;
        }
        let mut n = 0;
        let (i0, i1) = (
            (r.x0 - self.x0).floor().max(0.0) as usize,
            (r.x1 - self.x0).ceil().max(0.0) as usize,
        );
        let (j0, j1) = (
            (r.y0 - self.y0).floor().max(0.0) as usize,
            (r.y1 - self.y0).ceil().max(0.0) as usize,
        );
        for j in j0..=j1.min(self.h - 1) {
            for i in i0..=i1.min(self.w - 1) {
                n += usize::from(self.on[j * self.w + i]);
            }
        }
        n
    }
}

/// The series' traces in drawing order, with their legend styles (by series index).
fn traces(panel: &Panel, a: &Axes) -> (Vec<Trace>, Vec<LineStyle>) {
    let map = |x: f64, y: f64| {
        let inside = |v: f64, lo: f64, hi: f64| v.is_finite() && v >= lo && v <= hi;
        (inside(x, a.x.lo, a.x.hi) && inside(y, a.y.lo, a.y.hi)).then(|| {
            (
                a.plot.x0 + (x - a.x.lo) / (a.x.hi - a.x.lo) * a.plot.w(),
                a.plot.y1 - (y - a.y.lo) / (a.y.hi - a.y.lo) * a.plot.h(),
            )
        })
    };
    let lines: Vec<Vec<Vec<(f64, f64)>>> = panel
        .series
        .iter()
        .map(|s| polyline(&s.x, &s.y, map))
        .collect();
    let rasters: Vec<Raster> = lines
        .iter()
        .map(|l| {
            let mut r = Raster::new(&a.plot);
            r.trace(l);
            r
        })
        .collect();
    let mut styles: Vec<LineStyle> = panel
        .series
        .iter()
        .map(|s| {
            if s.faint {
                LineStyle::Faint
            } else {
                LineStyle::Solid
            }
        })
        .collect();
    for i in 0..panel.series.len() {
        if styles[i] == LineStyle::Faint {
            continue;
        }
        let later: Vec<usize> = (i + 1..panel.series.len())
            .filter(|j| !panel.series[*j].faint)
            .collect();
        if later.is_empty() {
            continue;
        }
        let (mut own, mut under) = (0usize, 0usize);
        for k in 0..rasters[i].on.len() {
            if rasters[i].on[k] {
                own += 1;
                under += usize::from(later.iter().any(|j| rasters[*j].on[k]));
            }
        }
        if own > 0 && under as f64 >= HIDDEN * own as f64 {
            styles[i] = LineStyle::Dashed;
        }
    }
    let hlines = panel.hlines.iter().map(|(v, _)| Trace {
        color: GREY,
        style: LineStyle::Reference,
        pieces: polyline(&[a.x.lo, a.x.hi], &[*v, *v], map),
    });
    let mut out: Vec<Trace> = hlines.collect();
    for pass in [LineStyle::Faint, LineStyle::Solid, LineStyle::Dashed] {
        for (i, s) in panel.series.iter().enumerate() {
            if styles[i] != pass {
                continue;
            }
            let color = if pass == LineStyle::Faint {
                pale(s.color)
            } else {
                s.color
            };
            let pieces = if pass == LineStyle::Dashed {
                dashes(&lines[i])
            } else {
                lines[i].clone()
            };
            out.push(Trace {
                color,
                style: pass,
                pieces,
            });
        }
    }
    (out, styles)
}

/// `c` mixed with 75 % white.
pub fn pale(c: RGBColor) -> RGBColor {
    let m = |v: u8| (f64::from(v) * 0.25 + 255.0 * 0.75).round() as u8;
    RGBColor(m(c.0), m(c.1), m(c.2))
}

/// The polylines cut into dashes by pixel column: 8 px drawn, 6 px left out.
fn dashes(lines: &[Vec<(f64, f64)>]) -> Vec<Vec<(f64, f64)>> {
    let on = |x: f64| x.rem_euclid(14.0) < 8.0;
    let mut out = Vec::new();
    for piece in lines {
        let mut dash: Vec<(f64, f64)> = Vec::new();
        for p in piece {
            if on(p.0) {
                dash.push(*p);
            } else if !dash.is_empty() {
                out.push(std::mem::take(&mut dash));
            }
        }
        if !dash.is_empty() {
            out.push(dash);
        }
    }
    out.retain(|d| d.len() > 1);
    out
}

/// Legend entries relative to the box's top left corner, and the box's size.
/// Legend entries relative to the box's top left corner, in `columns` (filled row by row),
/// and the box's size.
fn legend_entries(
    panel: &Panel,
    styles: &[LineStyle],
    columns: usize,
) -> (Vec<LegendEntry>, (f64, f64)) {
    let mut items: Vec<(String, RGBColor, LineStyle)> = panel
        .hlines
        .iter()
        .map(|(_, l)| (l.clone(), GREY, LineStyle::Reference))
        .collect();
    for (s, style) in panel.series.iter().zip(styles) {
        let (label, color) = match style {
            LineStyle::Dashed => (format!("{}, dashed: coincides", s.label), s.color),
            LineStyle::Faint => (s.label.clone(), pale(s.color)),
            _ => (s.label.clone(), s.color),
        };
        items.push((label, color, *style));
    }
    let columns = columns.clamp(1, items.len().max(1));
    let (_, row_h) = text_size("Ag", LEGEND_SIZE);
    let row = row_h + 4.0;
    // Each column as wide as its widest entry (sample, gap, text), 16 px between columns.
    let mut col_w = vec![0.0f64; columns];
    for (i, (label, _, _)) in items.iter().enumerate() {
        let w = SAMPLE + 6.0 + text_size(label, LEGEND_SIZE).0;
        col_w[i % columns] = col_w[i % columns].max(w);
    }
    let col_x: Vec<f64> = (0..columns)
        .map(|c| PAD + col_w[..c].iter().map(|w| w + 16.0).sum::<f64>())
        .collect();
    let entries: Vec<LegendEntry> = items
        .into_iter()
        .enumerate()
        .map(|(i, (label, color, style))| {
            let (x, y) = (col_x[i % columns], PAD + (i / columns) as f64 * row);
            let text = text_at(&label, LEGEND_SIZE, (x + SAMPLE + 6.0, y));
            let yc = y + row_h / 2.0;
            LegendEntry {
                sample: ((x, yc), (x + SAMPLE, yc)),
                color,
                style,
                text,
            }
        })
        .collect();
    let rows = entries.len().div_ceil(columns);
    let width = col_x[columns - 1] + col_w[columns - 1] + PAD;
    let height = 2.0 * PAD + rows as f64 * row - 4.0;
    (entries, (width, height))
}

fn place(
    entries: &[LegendEntry],
    at: (f64, f64),
    size: (f64, f64),
    placement: Placement,
) -> Legend {
    let shift = |(x, y): (f64, f64)| (x + at.0, y + at.1);
    Legend {
        rect: Rect::new(at.0, at.1, at.0 + size.0, at.1 + size.1),
        placement,
        entries: entries
            .iter()
            .map(|e| LegendEntry {
                sample: (shift(e.sample.0), shift(e.sample.1)),
                color: e.color,
                style: e.style,
                text: TextBox {
                    rect: Rect::new(
                        e.text.rect.x0 + at.0,
                        e.text.rect.y0 + at.1,
                        e.text.rect.x1 + at.0,
                        e.text.rect.y1 + at.1,
                    ),
                    ..e.text.clone()
                },
            })
            .collect(),
    }
}

/// The legend's box in each corner of `plot`.
pub fn corners(plot: &Rect, (w, h): (f64, f64)) -> [(Placement, (f64, f64)); 4] {
    let (l, r) = (plot.x0 + INSET, plot.x1 - INSET - w);
    let (t, b) = (plot.y0 + INSET, plot.y1 - INSET - h);
    [
        (Placement::TopRight, (r, t)),
        (Placement::TopLeft, (l, t)),
        (Placement::BottomRight, (r, b)),
        (Placement::BottomLeft, (l, b)),
    ]
}

fn layout_panel(panel: &Panel, outer: Rect) -> PanelLayout {
    let (xr, yr) = data_ranges(panel);
    let n_entries = panel.series.len() + panel.hlines.len();
    let finish = |a: Axes, traces: Vec<Trace>, legend: Option<Legend>| PanelLayout {
        outer,
        plot: a.plot,
        title: a.title,
        x_desc: a.x_desc,
        y_desc: a.y_desc,
        x: a.x,
        y: a.y,
        traces,
        legend,
    };
    let (mut headroom, mut columns) = (0.0, 1);
    for _ in 0..2 {
        let y = (yr.0, yr.1 + (yr.1 - yr.0) * headroom / (1.0 - headroom));
        let a = axes(panel, outer, xr, y, 0.0);
        let (traces, styles) = traces(panel, &a);
        if n_entries <= 1 {
            return finish(a, traces, None);
        }
        let (entries, size) = legend_entries(panel, &styles, columns);
        let mut raster = Raster::new(&a.plot);
        for t in &traces {
            raster.trace(&t.pieces);
        }
        let fits = size.0 + 2.0 * INSET <= a.plot.w() && size.1 + 2.0 * INSET <= a.plot.h();
        let best = corners(&a.plot, size)
            .into_iter()
            .map(|(p, at)| {
                let r = Rect::new(at.0, at.1, at.0 + size.0, at.1 + size.1);
                (raster.count(&r.inflate(CLEARANCE + 1.0)), p, at)
            })
            .min_by_key(|c| c.0);
        if let (true, Some((0, p, at))) = (fits, best) {
            return finish(a, traces, Some(place(&entries, at, size, p)));
        }
        // Room at the top for the legend and its margins, plus a few pixels; the legend in
        // two columns if they fit, so that the headroom is low.
        if n_entries >= 3 {
            let (_, (w2, _)) = legend_entries(panel, &styles, 2);
            columns = if w2 + 2.0 * INSET <= a.plot.w() { 2 } else { 1 };
        }
        let (_, size) = legend_entries(panel, &styles, columns);
        headroom = (size.1 + 2.0 * INSET + CLEARANCE + 4.0) / a.plot.h();
        if headroom > 0.4 {
            break;
        }
    }
    // Outside, right of the plot area, in one column.
    let (_, styles) = traces(panel, &axes(panel, outer, xr, yr, 0.0));
    let (_, (w1, _)) = legend_entries(panel, &styles, 1);
    let reserve = w1 + 10.0;
    let a = axes(panel, outer, xr, yr, reserve);
    let (traces, styles) = traces(panel, &a);
    let (entries, size) = legend_entries(panel, &styles, 1);
    let at = (a.plot.x1 + 10.0, a.plot.y0);
    let legend = place(&entries, at, size, Placement::Outside);
    finish(a, traces, Some(legend))
}
