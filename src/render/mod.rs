//! Pictures. This module is the raster part, ours: an RGB canvas, cost and value maps on the
//! viridis colour map, paths with start/goal markers. [`figure`] (feature `plots`) composes
//! them into figures with titles, colour bars and legends, and draws line charts, with
//! `plotters`; the caller writes a canvas out with `io::png`.

#[cfg(feature = "plots")]
pub mod figure;
pub mod graph;

/// An RGB colour.
pub type Rgb = [u8; 3];

/// White.
pub const WHITE: Rgb = [255, 255, 255];
/// Black.
pub const BLACK: Rgb = [0, 0, 0];
/// The expert's path.
pub const EXPERT: Rgb = [255, 255, 255];
/// The learned planner's path.
pub const PLANNED: Rgb = [255, 40, 160];
/// The loss-augmented plan.
pub const AUGMENTED: Rgb = [255, 170, 0];
/// The start marker.
pub const START: Rgb = [40, 220, 60];
/// The goal marker.
pub const GOAL: Rgb = [230, 30, 30];

/// An RGB image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// RGB bytes, row-major (3 per pixel).
    pub pixels: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `bg`.
    pub fn new(width: usize, height: usize, bg: Rgb) -> Self {
        let mut pixels = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            pixels.extend_from_slice(&bg);
        }
        Canvas {
            width,
            height,
            pixels,
        }
    }
    /// Sets a pixel (ignored outside the canvas).
    #[inline]
    pub fn put(&mut self, x: isize, y: isize, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.pixels[i..i + 3].copy_from_slice(&c);
        }
    }
    /// Fills a rectangle.
    pub fn rect(&mut self, x: isize, y: isize, w: usize, h: usize, c: Rgb) {
        for yy in y..y + h as isize {
            for xx in x..x + w as isize {
                self.put(xx, yy, c);
            }
        }
    }
    /// A filled disc.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let ri = r.ceil() as isize;
        for dy in -ri..=ri {
            for dx in -ri..=ri {
                if (dx * dx + dy * dy) as f64 <= r * r {
                    self.put(cx as isize + dx, cy as isize + dy, c);
                }
            }
        }
    }
    /// A thick line segment.
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, width: f64, c: Rgb) {
        let steps = ((x1 - x0).abs().max((y1 - y0).abs()) * 2.0).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            self.disc(x0 + t * (x1 - x0), y0 + t * (y1 - y0), width / 2.0, c);
        }
    }
    /// Copies `other` with its top-left corner at (x, y).
    pub fn blit(&mut self, other: &Canvas, x: usize, y: usize) {
        for r in 0..other.height {
            for c in 0..other.width {
                let i = (r * other.width + c) * 3;
                self.put(
                    (x + c) as isize,
                    (y + r) as isize,
                    [other.pixels[i], other.pixels[i + 1], other.pixels[i + 2]],
                );
            }
        }
    }
}

/// Line colours for charts with several series, in order: blue, purple, red, orange, green.
pub const SERIES_COLOURS: [Rgb; 5] = [
    [30, 90, 200],
    [120, 40, 160],
    [220, 60, 40],
    [230, 150, 20],
    [40, 160, 60],
];

/// Viridis-like perceptual colour map, t ∈ [0, 1].
pub fn viridis(t: f64) -> Rgb {
    const STOPS: [[f64; 3]; 9] = [
        [68.0, 1.0, 84.0],
        [71.0, 44.0, 122.0],
        [59.0, 81.0, 139.0],
        [44.0, 113.0, 142.0],
        [33.0, 144.0, 141.0],
        [39.0, 173.0, 129.0],
        [92.0, 200.0, 99.0],
        [170.0, 220.0, 50.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * (STOPS.len() - 1) as f64;
    let i = (f as usize).min(STOPS.len() - 2);
    let u = f - i as f64;
    let mut out = [0u8; 3];
    for k in 0..3 {
        out[k] = (STOPS[i][k] + u * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8;
    }
    out
}

/// Pixels per cell so that a map of `n` cells across is drawn about `target` pixels wide.
pub fn cell_scale(n: usize, target: usize) -> usize {
    (target / n.max(1)).max(1)
}

/// How values map to colours: viridis over [low, high], of ln(value) when `log`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourScale {
    /// The value at the scale's first colour.
    pub low: f64,
    /// The value at its last colour.
    pub high: f64,
    /// Whether colours follow ln(value) (values > 0).
    pub log: bool,
}

/// The scale of a cost map: log cost between the 2nd and 98th percentile of the passable
/// cells (so that a few extreme cells do not wash out the rest).
pub fn cost_scale(cost: &[f64]) -> ColourScale {
    let mut logs: Vec<f64> = cost
        .iter()
        .filter(|c| c.is_finite() && **c > 0.0)
        .map(|c| c.ln())
        .collect();
    logs.sort_by(|a, b| a.total_cmp(b));
    let (low, high) = if logs.is_empty() {
        (0.0, 1.0)
    } else {
        let q = |p: f64| logs[((logs.len() - 1) as f64 * p) as usize];
        let (a, b) = (q(0.02), q(0.98));
        if b > a {
            (a, b)
        } else {
            (a - 0.5, a + 0.5)
        }
    };
    ColourScale {
        low,
        high,
        log: true,
    }
}

/// Values (row-major, `rows × cols`) as an image, `scale` pixels per cell, on the colour
/// scale `s`; non-finite values (blocked cells) black.
pub fn raster(rows: usize, cols: usize, values: &[f64], scale: usize, s: &ColourScale) -> Canvas {
    let mut img = Canvas::new(cols * scale, rows * scale, BLACK);
    for r in 0..rows {
        for c in 0..cols {
            let v = values[r * cols + c];
            let x = if s.log { v.ln() } else { v };
            let col = if x.is_finite() {
                viridis((x - s.low) / (s.high - s.low))
            } else {
                BLACK
            };
            img.rect(
                (c * scale) as isize,
                (r * scale) as isize,
                scale,
                scale,
                col,
            );
        }
    }
    img
}

/// Draws a path of cells as a thick polyline with start (green disc) and goal (red square)
/// markers.
pub fn draw_path(img: &mut Canvas, path: &[(usize, usize)], scale: usize, color: Rgb, width: f64) {
    let s = scale as f64;
    let centre = |&(r, c): &(usize, usize)| ((c as f64 + 0.5) * s, (r as f64 + 0.5) * s);
    for w in path.windows(2) {
        let (a, b) = (centre(&w[0]), centre(&w[1]));
        img.line(a.0, a.1, b.0, b.1, width, color);
    }
    if let (Some(first), Some(last)) = (path.first(), path.last()) {
        draw_markers(img, centre(first), centre(last), width);
    }
}

/// The start (green disc) and goal (red square) markers of a path drawn `width` pixels
/// wide, each with a black outline, at pixel centres `start` and `goal`.
pub fn draw_markers(img: &mut Canvas, start: (f64, f64), goal: (f64, f64), width: f64) {
    let m = (width * 2.5).max(9.0);
    let (x, y) = start;
    img.disc(x, y, m / 2.0 + 1.5, BLACK);
    img.disc(x, y, m / 2.0, START);
    let (x, y) = goal;
    let h = m as usize + 3;
    img.rect(
        x as isize - h as isize / 2,
        y as isize - h as isize / 2,
        h,
        h,
        BLACK,
    );
    img.rect(
        x as isize - (h as isize - 3) / 2,
        y as isize - (h as isize - 3) / 2,
        h - 3,
        h - 3,
        GOAL,
    );
}
