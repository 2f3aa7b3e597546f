//! Pictures: cost maps, feature maps, paths with start/goal markers, side-by-side panels
//! with captions, and line plots. Pure pixel work into an RGB canvas; the caller writes it
//! out with [`crate::io::png`].

mod font;

/// An RGB colour.
pub type Rgb = [u8; 3];

pub const WHITE: Rgb = [255, 255, 255];
pub const BLACK: Rgb = [0, 0, 0];
pub const EXPERT: Rgb = [255, 255, 255];
pub const PLANNED: Rgb = [255, 40, 160];
pub const AUGMENTED: Rgb = [255, 170, 0];
pub const START: Rgb = [40, 220, 60];
pub const GOAL: Rgb = [230, 30, 30];

/// An RGB image, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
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
    /// Text in the 5×7 font at integer `scale`, top-left at (x, y).
    pub fn text(&mut self, x: isize, y: isize, s: &str, scale: usize, c: Rgb) {
        let mut cx = x;
        for ch in s.chars() {
            let g = font::glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (1 << (4 - col)) != 0 {
                        self.rect(
                            cx + (col * scale) as isize,
                            y + (row * scale) as isize,
                            scale,
                            scale,
                            c,
                        );
                    }
                }
            }
            cx += (6 * scale) as isize;
        }
    }
    /// Width in pixels of `s` at `scale`.
    pub fn text_width(s: &str, scale: usize) -> usize {
        s.chars().count() * 6 * scale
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

/// A cost map as an image: viridis of log cost, normalised between the 2nd and 98th
/// percentile of the passable cells; blocked cells black. Low cost is dark.
pub fn cost_image(rows: usize, cols: usize, cost: &[f64], scale: usize) -> Canvas {
    let mut logs: Vec<f64> = cost
        .iter()
        .filter(|c| c.is_finite())
        .map(|c| c.ln())
        .collect();
    logs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let (lo, hi) = if logs.is_empty() {
        (0.0, 1.0)
    } else {
        let q = |p: f64| logs[((logs.len() - 1) as f64 * p) as usize];
        let (a, b) = (q(0.02), q(0.98));
        if b > a {
            (a, b)
        } else {
            (a, a + 1.0)
        }
    };
    let mut img = Canvas::new(cols * scale, rows * scale, BLACK);
    for r in 0..rows {
        for c in 0..cols {
            let v = cost[r * cols + c];
            let col = if v.is_finite() {
                viridis((v.ln() - lo) / (hi - lo))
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
        let m = (width * 2.5).max(9.0);
        let (x, y) = centre(first);
        img.disc(x, y, m / 2.0 + 1.5, BLACK);
        img.disc(x, y, m / 2.0, START);
        let (x, y) = centre(last);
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
}

/// Panels side by side, each with a caption above, on a white background.
pub fn panels(items: &[(&str, &Canvas)]) -> Canvas {
    let pad = 12;
    let caption = 2;
    let cap_h = 7 * caption + 10;
    let w: usize = items.iter().map(|(_, c)| c.width).sum::<usize>() + pad * (items.len() + 1);
    let h = items.iter().map(|(_, c)| c.height).max().unwrap_or(0) + cap_h + 2 * pad;
    let mut out = Canvas::new(w, h, WHITE);
    let mut x = pad;
    for (title, img) in items {
        out.text(x as isize, pad as isize, title, caption, BLACK);
        out.blit(img, x, pad + cap_h);
        x += img.width + pad;
    }
    out
}

/// A legend strip: coloured swatches with labels.
pub fn legend(entries: &[(Rgb, &str)], width: usize) -> Canvas {
    let mut out = Canvas::new(width, 28, WHITE);
    let mut x = 12isize;
    for (c, label) in entries {
        out.rect(x, 7, 14, 14, BLACK);
        out.rect(x + 2, 9, 10, 10, *c);
        out.text(x + 20, 8, label, 2, BLACK);
        x += 20 + Canvas::text_width(label, 2) as isize + 24;
    }
    out
}

/// Stacks canvases vertically (left-aligned) on white.
pub fn stack(items: &[&Canvas]) -> Canvas {
    let w = items.iter().map(|c| c.width).max().unwrap_or(0);
    let h = items.iter().map(|c| c.height).sum();
    let mut out = Canvas::new(w, h, WHITE);
    let mut y = 0;
    for c in items {
        out.blit(c, 0, y);
        y += c.height;
    }
    out
}

/// One data series of a line plot.
pub struct Series<'a> {
    pub label: &'a str,
    pub color: Rgb,
    pub points: &'a [(f64, f64)],
}

fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() * step;
    let mut t = Vec::new();
    let mut v = start;
    while v <= hi + 1e-9 * span {
        t.push(v);
        v += step;
    }
    t
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else if a >= 100.0 || v.fract() == 0.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.3}")
    }
}

/// A line plot with axes, tick labels, a title and a legend. Each series is drawn on its own
/// vertical scale (its range is given in the legend); the first series' scale is labelled on
/// the left axis, the second's on the right.
pub fn line_plot(
    title: &str,
    x_label: &str,
    series: &[Series],
    width: usize,
    height: usize,
) -> Canvas {
    let mut img = Canvas::new(width, height, WHITE);
    let (left, right, top, bottom) = (70usize, 70usize, 40usize, 50usize);
    let (pw, ph) = (width - left - right, height - top - bottom);
    img.text(left as isize, 6, title, 2, BLACK);
    let xs = series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let (xmin, xmax) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let (xmin, xmax) = if xmax > xmin {
        (xmin, xmax)
    } else {
        (0.0, 1.0)
    };
    // axes
    img.rect(left as isize, top as isize, 2, ph, BLACK);
    img.rect(left as isize, (top + ph) as isize, pw, 2, BLACK);
    for t in nice_ticks(xmin, xmax, 6) {
        let px = left as f64 + (t - xmin) / (xmax - xmin) * pw as f64;
        img.rect(px as isize, (top + ph) as isize, 1, 6, BLACK);
        let s = fmt_tick(t);
        img.text(
            px as isize - Canvas::text_width(&s, 1) as isize / 2,
            (top + ph + 10) as isize,
            &s,
            1,
            BLACK,
        );
    }
    img.text(
        (left + pw / 2 - Canvas::text_width(x_label, 2) / 2) as isize,
        (height - 22) as isize,
        x_label,
        2,
        BLACK,
    );
    for (k, s) in series.iter().enumerate() {
        let ys = s.points.iter().map(|p| p.1).filter(|y| y.is_finite());
        let (ymin, ymax) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
        if !ymin.is_finite() {
            continue;
        }
        let (ymin, ymax) = if ymax > ymin {
            (ymin, ymax)
        } else {
            (ymin - 0.5, ymin + 0.5)
        };
        if k == 1 {
            img.rect((left + pw) as isize, top as isize, 2, ph, BLACK);
            for t in nice_ticks(ymin, ymax, 5) {
                let py = top as f64 + ph as f64 - (t - ymin) / (ymax - ymin) * ph as f64;
                img.rect((left + pw) as isize, py as isize, 6, 1, BLACK);
                img.text(
                    (left + pw + 10) as isize,
                    py as isize - 3,
                    &fmt_tick(t),
                    1,
                    s.color,
                );
            }
        }
        if k == 0 {
            for t in nice_ticks(ymin, ymax, 5) {
                let py = top as f64 + ph as f64 - (t - ymin) / (ymax - ymin) * ph as f64;
                img.rect(left as isize - 6, py as isize, 6, 1, BLACK);
                for gx in (left..left + pw).step_by(6) {
                    img.put(gx as isize, py as isize, [210, 210, 210]);
                }
                let l = fmt_tick(t);
                img.text(
                    left as isize - 10 - Canvas::text_width(&l, 1) as isize,
                    py as isize - 3,
                    &l,
                    1,
                    s.color,
                );
            }
        }
        let map = |&(x, y): &(f64, f64)| {
            (
                left as f64 + (x - xmin) / (xmax - xmin) * pw as f64,
                top as f64 + ph as f64 - (y - ymin) / (ymax - ymin) * ph as f64,
            )
        };
        for w in s.points.windows(2) {
            if w[0].1.is_finite() && w[1].1.is_finite() {
                let (a, b) = (map(&w[0]), map(&w[1]));
                img.line(a.0, a.1, b.0, b.1, 2.0, s.color);
            }
        }
        let label = format!("{} ({} to {})", s.label, fmt_tick(ymin), fmt_tick(ymax));
        let lx = left as isize + 12 + (k as isize) * (pw as isize / series.len().max(1) as isize);
        img.rect(lx, top as isize - 10, 16, 4, s.color);
        img.text(lx + 22, top as isize - 12, &label, 1, BLACK);
    }
    img
}

/// All series on one vertical scale (the plotter scales each series to its own range, so
/// every series is given the shared minimum and maximum as invisible end points).
pub fn line_plot_shared(title: &str, x_label: &str, series: &[Series]) -> Canvas {
    let lo = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let hi = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(f64::NEG_INFINITY, f64::max);
    let padded: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| {
            let mut v = vec![(s.points[0].0, lo), (s.points[0].0, f64::NAN)];
            v.extend_from_slice(s.points);
            v.push((s.points[s.points.len() - 1].0, f64::NAN));
            v.push((s.points[s.points.len() - 1].0, hi));
            v
        })
        .collect();
    let with: Vec<Series> = series
        .iter()
        .zip(&padded)
        .map(|(s, p)| Series {
            label: s.label,
            color: s.color,
            points: p,
        })
        .collect();
    line_plot(title, x_label, &with, 900, 420)
}
