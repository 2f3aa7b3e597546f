//! Figures that explain themselves: titled panels of rasters with colour bars and a legend,
//! and line charts with labelled axes, ticks and a legend. Layout, text, axes and legends are
//! drawn by `plotters` (bitmap backend) on our RGB [`Canvas`], with DejaVu Sans embedded so
//! that every machine draws the same text; the rasters and path overlays are ours.

use super::{raster, Canvas, ColourScale, Rgb, BLACK, GOAL, START, WHITE};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::sync::OnceLock;

/// Where a line chart puts its legend (inside the plot area).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LegendPosition {
    /// Top left.
    UpperLeft,
    /// Top right.
    UpperRight,
    /// Right, halfway up.
    MiddleRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom right.
    LowerRight,
}

impl LegendPosition {
    fn plotters(self) -> SeriesLabelPosition {
        match self {
            LegendPosition::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendPosition::UpperRight => SeriesLabelPosition::UpperRight,
            LegendPosition::MiddleRight => SeriesLabelPosition::MiddleRight,
            LegendPosition::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendPosition::LowerRight => SeriesLabelPosition::LowerRight,
        }
    }
}

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Why a figure could not be drawn.
#[derive(Debug, thiserror::Error)]
#[error("drawing a figure: {0}")]
#[non_exhaustive]
pub struct RenderError(String);

fn failed<E: std::fmt::Debug>(e: E) -> RenderError {
    RenderError(format!("{e:?}"))
}

fn ensure_font() -> Result<(), RenderError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err(RenderError("the embedded font cannot be read".into()))
    }
}

fn colour(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn text(size: u32) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font()).color(&BLACK_RGB)
}

const BLACK_RGB: RGBColor = RGBColor(BLACK[0], BLACK[1], BLACK[2]);
const WHITE_RGB: RGBColor = RGBColor(WHITE[0], WHITE[1], WHITE[2]);

/// A colour bar under a raster: the colour scale it was drawn with, and what the values are
/// (with units).
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBar {
    /// The scale the raster was drawn with.
    pub scale: ColourScale,
    /// What the values are, with units.
    pub label: String,
}

/// One entry of a legend.
#[derive(Debug, Clone, PartialEq)]
pub enum Key {
    /// A path drawn in this colour.
    Line(Rgb, String),
    /// A filled square of this colour (a terrain class, an area).
    Swatch(Rgb, String),
    /// The start marker of [`draw_path`](super::draw_path) (green disc).
    Start,
    /// The goal marker of [`draw_path`](super::draw_path) (red square).
    Goal,
}

/// A raster with a title above it and an optional colour bar below.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The title above the raster.
    pub title: String,
    /// The raster.
    pub image: Canvas,
    /// The colour bar below, if any.
    pub colour_bar: Option<ColourBar>,
}

/// Panels on a grid of `columns`, under a title, above a legend and notes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figure {
    /// The figure's title.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row (0 = all in one row).
    pub columns: usize,
    /// Entries of the legend.
    pub legend: Vec<Key>,
    /// Lines of explanation under the legend.
    pub notes: Vec<String>,
}

const PAD: i32 = 14;
const TITLE_H: i32 = 38;
const SUBTITLE_H: i32 = 26;
const BAR_H: i32 = 70;
const LEGEND_H: i32 = 30;
const NOTE_H: i32 = 22;

fn text_width(area: &DrawingArea<BitMapBackend, Shift>, s: &str, size: u32) -> i32 {
    area.estimate_text_size(s, &text(size))
        .map(|(w, _)| w as i32)
        .unwrap_or(s.chars().count() as i32 * size as i32 * 6 / 10)
}

/// Lays out legend keys in rows no wider than `width`: (key, x, row) per key.
fn legend_layout(
    area: &DrawingArea<BitMapBackend, Shift>,
    keys: &[Key],
    width: i32,
) -> Vec<(usize, i32, i32)> {
    let mut out = Vec::new();
    let (mut x, mut row) = (PAD, 0);
    for (i, k) in keys.iter().enumerate() {
        let w = 40 + text_width(area, key_label(k), 16) + 26;
        if x + w > width - PAD && x > PAD {
            x = PAD;
            row += 1;
        }
        out.push((i, x, row));
        x += w;
    }
    out
}

fn key_label(k: &Key) -> &str {
    match k {
        Key::Line(_, s) | Key::Swatch(_, s) => s,
        Key::Start => "start",
        Key::Goal => "goal",
    }
}

/// A filled square of half-side `r` around `centre` with a 2-pixel black frame.
fn framed_square(
    area: &DrawingArea<BitMapBackend, Shift>,
    (cx, cy): (i32, i32),
    r: i32,
    c: Rgb,
) -> Result<(), RenderError> {
    for (half, fill) in [(r, BLACK_RGB), (r - 2, colour(c))] {
        area.draw(&Rectangle::new(
            [(cx - half, cy - half), (cx + half, cy + half)],
            fill.filled(),
        ))
        .map_err(failed)?;
    }
    Ok(())
}

fn draw_key(
    area: &DrawingArea<BitMapBackend, Shift>,
    k: &Key,
    x: i32,
    y: i32,
) -> Result<(), RenderError> {
    let cy = y + LEGEND_H / 2;
    match k {
        Key::Line(c, _) => {
            area.draw(&PathElement::new(
                vec![(x, cy), (x + 30, cy)],
                BLACK_RGB.stroke_width(7),
            ))
            .map_err(failed)?;
            area.draw(&PathElement::new(
                vec![(x + 1, cy), (x + 29, cy)],
                colour(*c).stroke_width(4),
            ))
            .map_err(failed)?;
        }
        Key::Swatch(c, _) => framed_square(area, (x + 15, cy), 9, *c)?,
        Key::Start => {
            area.draw(&Circle::new((x + 15, cy), 8, BLACK_RGB.filled()))
                .map_err(failed)?;
            area.draw(&Circle::new((x + 15, cy), 6, colour(START).filled()))
                .map_err(failed)?;
        }
        Key::Goal => framed_square(area, (x + 15, cy), 8, GOAL)?,
    }
    area.draw_text(key_label(k), &text(16), (x + 38, cy - 8))
        .map_err(failed)?;
    Ok(())
}

/// Tick values of a colour bar: five values evenly spaced on its scale.
fn bar_ticks(s: &ColourScale) -> Vec<(f64, f64)> {
    (0..5)
        .map(|i| {
            let t = i as f64 / 4.0;
            let v = s.low + t * (s.high - s.low);
            (t, if s.log { v.exp() } else { v })
        })
        .collect()
}

/// A number with three significant digits, without noise.
pub fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let digits = (2 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

fn draw_colour_bar(
    area: &DrawingArea<BitMapBackend, Shift>,
    bar: &ColourBar,
    x: i32,
    y: i32,
    width: i32,
) -> Result<(), RenderError> {
    let (top, h) = (y + 8, 14);
    for i in 0..width {
        let t = i as f64 / (width - 1).max(1) as f64;
        area.draw(&Rectangle::new(
            [(x + i, top), (x + i + 1, top + h)],
            colour(super::viridis(t)).filled(),
        ))
        .map_err(failed)?;
    }
    area.draw(&Rectangle::new([(x, top), (x + width, top + h)], BLACK_RGB))
        .map_err(failed)?;
    for (t, v) in bar_ticks(&bar.scale) {
        let tx = x + (t * (width - 1) as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(tx, top + h), (tx, top + h + 5)],
            BLACK_RGB,
        ))
        .map_err(failed)?;
        let label = short_number(v);
        let lw = text_width(area, &label, 14);
        let lx = (tx - lw / 2).clamp(x - 10, x + width - lw + 10);
        area.draw_text(&label, &text(14), (lx, top + h + 7))
            .map_err(failed)?;
    }
    let lw = text_width(area, &bar.label, 15);
    area.draw_text(
        &bar.label,
        &text(15),
        (x + (width - lw).max(0) / 2, top + h + 27),
    )
    .map_err(failed)?;
    Ok(())
}

/// Wraps `s` into lines no wider than `width` pixels at `size`.
fn wrap(area: &DrawingArea<BitMapBackend, Shift>, s: &str, size: u32, width: i32) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in s.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if text_width(area, &candidate, size) > width && !line.is_empty() {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

/// Runs `draw` on a plotters area over `canvas`.
fn on_canvas(
    canvas: &mut Canvas,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> Result<(), RenderError>,
) -> Result<(), RenderError> {
    ensure_font()?;
    let (w, h) = (canvas.width as u32, canvas.height as u32);
    let backend =
        BitMapBackend::with_buffer_and_format(&mut canvas.pixels, (w, h)).map_err(failed)?;
    let area = backend.into_drawing_area();
    draw(&area)?;
    area.present().map_err(failed)?;
    Ok(())
}

/// Measures text before a canvas of the final size exists.
fn measure<T>(f: impl FnOnce(&DrawingArea<BitMapBackend, Shift>) -> T) -> Result<T, RenderError> {
    ensure_font()?;
    let mut buf = vec![0u8; 3];
    let backend = BitMapBackend::with_buffer_and_format(&mut buf, (1, 1)).map_err(failed)?;
    let area = backend.into_drawing_area();
    let out = f(&area);
    Ok(out)
}

impl Figure {
    /// Draws the figure.
    pub fn render(&self) -> Result<Canvas, RenderError> {
        let n = self.panels.len().max(1);
        let columns = if self.columns == 0 {
            n
        } else {
            self.columns.min(n)
        };
        let rows = n.div_ceil(columns);
        let cw = self.panels.iter().map(|p| p.image.width).max().unwrap_or(0) as i32;
        let ch = self
            .panels
            .iter()
            .map(|p| p.image.height)
            .max()
            .unwrap_or(0) as i32;
        let bars = self.panels.iter().any(|p| p.colour_bar.is_some());
        let cell_h = SUBTITLE_H + ch + if bars { BAR_H } else { 8 };
        let width = (PAD + columns as i32 * (cw + PAD)).max(640);
        let title_h = if self.title.is_empty() { 0 } else { TITLE_H };
        let (legend, notes) = measure(|a| {
            let legend = legend_layout(a, &self.legend, width);
            let notes: Vec<String> = self
                .notes
                .iter()
                .flat_map(|s| wrap(a, s, 15, width - 2 * PAD))
                .collect();
            (legend, notes)
        })?;
        let legend_rows = legend.iter().map(|l| l.2 + 1).max().unwrap_or(0);
        let body_top = PAD / 2 + title_h;
        let legend_top = body_top + rows as i32 * cell_h;
        let notes_top = legend_top + legend_rows * LEGEND_H + 4;
        let height = notes_top + notes.len() as i32 * NOTE_H + PAD;
        let mut canvas = Canvas::new(width as usize, height as usize, WHITE);
        let origin = |i: usize| {
            let (r, c) = ((i / columns) as i32, (i % columns) as i32);
            (PAD + c * (cw + PAD), body_top + r * cell_h)
        };
        for (i, p) in self.panels.iter().enumerate() {
            let (x, y) = origin(i);
            canvas.blit(&p.image, x as usize, (y + SUBTITLE_H) as usize);
        }
        on_canvas(&mut canvas, |a| {
            if !self.title.is_empty() {
                a.draw_text(&self.title, &text(22), (PAD, PAD / 2 + 6))
                    .map_err(failed)?;
            }
            for (i, p) in self.panels.iter().enumerate() {
                let (x, y) = origin(i);
                a.draw_text(&p.title, &text(17), (x, y + 4))
                    .map_err(failed)?;
                let (iw, ih) = (p.image.width as i32, p.image.height as i32);
                a.draw(&Rectangle::new(
                    [(x - 1, y + SUBTITLE_H - 1), (x + iw, y + SUBTITLE_H + ih)],
                    BLACK_RGB,
                ))
                .map_err(failed)?;
                if let Some(bar) = &p.colour_bar {
                    draw_colour_bar(a, bar, x + 10, y + SUBTITLE_H + ih, iw - 20)?;
                }
            }
            for &(k, x, row) in &legend {
                draw_key(a, &self.legend[k], x, legend_top + row * LEGEND_H)?;
            }
            for (i, line) in notes.iter().enumerate() {
                a.draw_text(line, &text(15), (PAD, notes_top + i as i32 * NOTE_H))
                    .map_err(failed)?;
            }
            Ok(())
        })?;
        Ok(canvas)
    }
}

/// A cost-map panel (`rows × cols` costs, +∞ blocked) with its colour bar, on the map's
/// [`cost_scale`](super::cost_scale).
pub fn cost_panel(title: &str, rows: usize, cols: usize, cost: &[f64], scale: usize) -> Panel {
    let s = super::cost_scale(cost);
    Panel {
        title: title.into(),
        image: raster(rows, cols, cost, scale, &s),
        colour_bar: Some(ColourBar {
            scale: s,
            label: "learned cost per cell (relative units)".into(),
        }),
    }
}

/// A graph panel `size` pixels wide: the graph drawn from `coords` with each edge
/// `(tail, head)` coloured by `cost[e]` on the [`cost_scale`](super::cost_scale) of the
/// costs (a colour bar labelled `cost_label` below), then every route of `routes` (node
/// lists, with their colours) on top, start and goal marked on the first.
pub fn graph_panel(
    title: &str,
    coords: &[[f64; 2]],
    edges: &[(usize, usize)],
    cost: &[f64],
    cost_label: &str,
    routes: &[(&[usize], super::Rgb)],
    size: usize,
) -> Panel {
    use super::graph::{draw_edges, draw_route, GraphView};
    let s = super::cost_scale(cost);
    let view = GraphView::fit(coords, size, size, 12.0);
    let mut image = super::Canvas::new(size, size, [250, 250, 250]);
    // thin lines for large networks, thicker for small ones
    let width = if edges.len() > 20_000 { 1.0 } else { 2.0 };
    draw_edges(&mut image, &view, coords, edges, cost, &s, width);
    for (k, (nodes, colour)) in routes.iter().enumerate().rev() {
        draw_route(
            &mut image,
            &view,
            coords,
            nodes,
            *colour,
            3.0 + 4.0 * k as f64,
            k == 0,
        );
    }
    Panel {
        title: title.into(),
        image,
        colour_bar: Some(ColourBar {
            scale: s,
            label: cost_label.into(),
        }),
    }
}

/// A panel of one feature layer (or any non-negative map) on a linear scale from 0 to `high`.
pub fn value_panel(
    title: &str,
    rows: usize,
    cols: usize,
    values: &[f64],
    scale: usize,
    high: f64,
    label: &str,
) -> Panel {
    let s = ColourScale {
        low: 0.0,
        high: if high > 0.0 { high } else { 1.0 },
        log: false,
    };
    Panel {
        title: title.into(),
        image: raster(rows, cols, values, scale, &s),
        colour_bar: Some(ColourBar {
            scale: s,
            label: label.into(),
        }),
    }
}

/// One line of a [`LineChart`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series<'a> {
    /// The legend's label.
    pub label: &'a str,
    /// The line's colour.
    pub color: Rgb,
    /// The (x, y) points, in order.
    pub points: &'a [(f64, f64)],
    /// Dashed (bounds, references) instead of solid.
    pub dashed: bool,
}

impl<'a> Series<'a> {
    /// A line of `points` labelled `label` in `color`, dashed for bounds and references.
    pub fn new(label: &'a str, color: Rgb, points: &'a [(f64, f64)], dashed: bool) -> Self {
        Series {
            label,
            color,
            points,
            dashed,
        }
    }
}

/// How the x axis labels its ticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TickLabels {
    /// The value itself.
    Plain,
    /// x is log₂ of a count: integer ticks are labelled 2^x (1, 2, 4, 8…), the others not.
    PowersOfTwo,
    /// x is log₁₀ of a count: integer ticks are labelled 10^x (10, 100, 1000…), the others not.
    PowersOfTen,
}

/// Tick labels with as many decimals as the tick spacing over `lo..hi` needs.
fn tick_label(v: f64, lo: f64, hi: f64) -> String {
    let step = ((hi - lo) / 10.0).abs();
    let a = v.abs().max((hi - lo).abs());
    if step > 0.0 && (1e-3..1e6).contains(&a) {
        let decimals = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.decimals$}")
    } else {
        short_number(v)
    }
}

fn power_label(v: f64, base: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        short_number(base.powf(v.round()))
    } else {
        String::new()
    }
}

/// A line chart with labelled axes, ticks, a legend and notes underneath.
#[derive(Debug, Clone, PartialEq)]
pub struct LineChart<'a> {
    /// The chart's title.
    pub title: &'a str,
    /// The x axis label, with units.
    pub x_label: &'a str,
    /// The y axis label, with units.
    pub y_label: &'a str,
    /// The lines.
    pub series: Vec<Series<'a>>,
    /// Lines of explanation under the chart.
    pub notes: Vec<String>,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Where the legend goes (where it hides no data).
    pub legend_at: LegendPosition,
    /// How x ticks are labelled.
    pub x_ticks: TickLabels,
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(1.0) {
        let d = (lo.abs() * 0.1).max(0.5);
        return (lo - d, hi + d);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

impl LineChart<'_> {
    /// Draws the chart. A series of one point shows as a marker; ranges of zero width are
    /// widened so that the points stay visible.
    pub fn render(&self) -> Result<Canvas, RenderError> {
        let notes: Vec<String> = measure(|a| {
            self.notes
                .iter()
                .flat_map(|s| wrap(a, s, 15, self.width as i32 - 2 * PAD))
                .collect()
        })?;
        let notes_h = notes.len() as i32 * NOTE_H + if notes.is_empty() { 0 } else { PAD };
        let mut canvas = Canvas::new(self.width, self.height + notes_h.max(0) as usize, WHITE);
        let (x0, x1) = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let (y0, y1) = range(
            self.series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        on_canvas(&mut canvas, |root| {
            let (chart_area, notes_area) = root.split_vertically(self.height as u32);
            let mut chart = ChartBuilder::on(&chart_area)
                .caption(self.title, text(22))
                .margin(16)
                .x_label_area_size(56)
                .y_label_area_size(84)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(failed)?;
            chart
                .configure_mesh()
                .x_desc(self.x_label)
                .y_desc(self.y_label)
                .axis_desc_style(text(18))
                .label_style(text(15))
                .x_label_formatter(&|v| match self.x_ticks {
                    TickLabels::Plain => tick_label(*v, x0, x1),
                    TickLabels::PowersOfTwo => power_label(*v, 2.0),
                    TickLabels::PowersOfTen => power_label(*v, 10.0),
                })
                .y_label_formatter(&|v| tick_label(*v, y0, y1))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(215, 215, 215))
                .draw()
                .map_err(failed)?;
            for s in &self.series {
                let c = colour(s.color);
                let style = c.stroke_width(3);
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                let anno = if s.dashed {
                    chart
                        .draw_series(DashedLineSeries::new(pts.clone(), 10, 6, style))
                        .map_err(failed)?
                } else {
                    chart
                        .draw_series(LineSeries::new(pts.clone(), style))
                        .map_err(failed)?
                };
                let dashed = s.dashed;
                anno.label(s.label).legend(move |(x, y)| {
                    let end = if dashed { x + 10 } else { x + 24 };
                    PathElement::new(vec![(x, y), (end, y)], c.stroke_width(3))
                });
                // markers where they can be told apart (and always for a single point)
                if pts.len() <= 40 {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))
                        .map_err(failed)?;
                }
            }
            chart
                .configure_series_labels()
                .label_font(text(15))
                .background_style(WHITE_RGB.mix(0.9))
                .border_style(BLACK_RGB)
                .position(self.legend_at.plotters())
                .draw()
                .map_err(failed)?;
            for (i, line) in notes.iter().enumerate() {
                notes_area
                    .draw_text(line, &text(15), (PAD, i as i32 * NOTE_H))
                    .map_err(failed)?;
            }
            Ok(())
        })?;
        Ok(canvas)
    }
}
