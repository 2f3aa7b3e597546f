//! Graphs drawn from their node coordinates: edges coloured by a value (a learned cost) on a
//! [`ColourScale`], routes as thick polylines with the start (green disc) and goal (red
//! square) markers of [`super::draw_path`]. Plain slices in, a [`Canvas`] out: no crate
//! types, so it sits with the rest of the raster code.

use super::{viridis, Canvas, ColourScale, Rgb, BLACK};

/// Where a graph's coordinates land on the canvas: the bounding box of the nodes fitted
/// into `width × height` pixels with a margin, aspect kept, y up (north up for x = east,
/// y = north coordinates).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraphView {
    min: [f64; 2],
    scale: f64,
    offset: [f64; 2],
    height: f64,
}

impl GraphView {
    /// A view of `coords` fitted into `width × height` pixels (at least 1 × 1) with a
    /// margin of `margin` pixels on every side.
    pub fn fit(coords: &[[f64; 2]], width: usize, height: usize, margin: f64) -> Self {
        let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in coords
            .iter()
            .filter(|p| p[0].is_finite() && p[1].is_finite())
        {
            for i in 0..2 {
                min[i] = min[i].min(p[i]);
                max[i] = max[i].max(p[i]);
            }
        }
        if !min[0].is_finite() {
            (min, max) = ([0.0; 2], [1.0; 2]);
        }
        let span = [(max[0] - min[0]).max(1e-12), (max[1] - min[1]).max(1e-12)];
        let (w, h) = (
            width.max(1) as f64 - 2.0 * margin,
            height.max(1) as f64 - 2.0 * margin,
        );
        let scale = (w / span[0]).min(h / span[1]).max(1e-12);
        // centred in the free direction
        let offset = [
            margin + (w - span[0] * scale) / 2.0,
            margin + (h - span[1] * scale) / 2.0,
        ];
        GraphView {
            min,
            scale,
            offset,
            height: height.max(1) as f64,
        }
    }

    /// The pixel (x, y) of a point.
    pub fn pixel(&self, p: [f64; 2]) -> (f64, f64) {
        let x = self.offset[0] + (p[0] - self.min[0]) * self.scale;
        let y = self.height - (self.offset[1] + (p[1] - self.min[1]) * self.scale);
        (x, y)
    }
}

/// Draws every edge `(tail, head)` as a line of `width` pixels coloured by `values[e]` on
/// `scale` (log when the scale is); edges with non-finite values in dark grey. Cheaper
/// edges are drawn last, so that a network's cheap roads stay visible where edges overlap.
pub fn draw_edges(
    img: &mut Canvas,
    view: &GraphView,
    coords: &[[f64; 2]],
    edges: &[(usize, usize)],
    values: &[f64],
    scale: &ColourScale,
    width: f64,
) {
    let mut order: Vec<usize> = (0..edges.len()).collect();
    order.sort_by(|&a, &b| values[b].total_cmp(&values[a]));
    for e in order {
        let (u, v) = edges[e];
        let (a, b) = (view.pixel(coords[u]), view.pixel(coords[v]));
        let x = if scale.log { values[e].ln() } else { values[e] };
        let colour = if x.is_finite() {
            viridis((x - scale.low) / (scale.high - scale.low))
        } else {
            [90, 90, 90]
        };
        img.line(a.0, a.1, b.0, b.1, width, colour);
    }
}

/// Draws a route through `nodes` (at least one) as a polyline of `width` pixels in
/// `colour`, with a black outline, and the start and goal markers when `markers`.
pub fn draw_route(
    img: &mut Canvas,
    view: &GraphView,
    coords: &[[f64; 2]],
    nodes: &[usize],
    colour: Rgb,
    width: f64,
    markers: bool,
) {
    let points: Vec<(f64, f64)> = nodes.iter().map(|&v| view.pixel(coords[v])).collect();
    for w in points.windows(2) {
        img.line(w[0].0, w[0].1, w[1].0, w[1].1, width + 2.0, BLACK);
    }
    for w in points.windows(2) {
        img.line(w[0].0, w[0].1, w[1].0, w[1].1, width, colour);
    }
    if !markers {
        return;
    }
    if let (Some(&start), Some(&goal)) = (points.first(), points.last()) {
        super::draw_markers(img, start, goal, width);
    }
}
