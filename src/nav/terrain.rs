//! Seeded overhead-map-like terrain: classes (road, trees, water, grass, buildings), slope
//! from a generated elevation, and smoothed proximity copies of the class layers (the ICML
//! 2006 experiment smooths its classes to propagate proximity). Every layer lies in [0, 1].
//! Generation is O(cells) per layer, so 1024² and larger maps take well under a second.

use crate::learn::GridMap;
use crate::rng::Rng;

/// The feature layers, in order.
pub const FEATURE_NAMES: [&str; 8] = [
    "road",
    "trees",
    "water",
    "grass",
    "slope",
    "near_road",
    "near_trees",
    "near_water",
];

/// Layer indices.
pub mod layer {
    /// Road (1 on road cells).
    pub const ROAD: usize = 0;
    /// Trees.
    pub const TREES: usize = 1;
    /// Water.
    pub const WATER: usize = 2;
    /// Grass.
    pub const GRASS: usize = 3;
    /// Slope.
    pub const SLOPE: usize = 4;
    /// Nearness to a road.
    pub const NEAR_ROAD: usize = 5;
    /// Nearness to trees.
    pub const NEAR_TREES: usize = 6;
    /// Nearness to water.
    pub const NEAR_WATER: usize = 7;
}

/// A generated map: features (H×W×8, cell-major) and the blocked mask (buildings).
#[derive(Debug, Clone)]
pub struct Terrain {
    /// Map side in cells.
    pub size: usize,
    /// Feature values, cell-major: cell x's layer j at `x·8 + j`.
    pub features: Vec<f32>,
    /// Blocked cells (buildings), row-major.
    pub blocked: Vec<bool>,
}

impl Terrain {
    /// Feature `j` of cell `x`.
    #[inline]
    pub fn f(&self, x: usize, j: usize) -> f32 {
        self.features[x * FEATURE_NAMES.len() + j]
    }
    /// As a validated [`GridMap`].
    pub fn to_map(&self) -> GridMap {
        GridMap::new(
            self.size,
            self.size,
            FEATURE_NAMES.len(),
            self.features.clone(),
            Some(self.blocked.clone()),
        )
        .expect("generated features are finite and in [0, 1]")
    }
}

/// Multi-octave value noise in [0, 1] on an n×n grid (bilinear interpolation of random
/// lattices with smoothstep weights).
pub fn value_noise(n: usize, base_cells: usize, octaves: usize, rng: &mut Rng) -> Vec<f32> {
    let mut out = vec![0f32; n * n];
    let mut amp = 1.0f32;
    let mut total = 0.0f32;
    let mut cells = base_cells.max(1);
    for _ in 0..octaves {
        let g = cells + 2;
        let lattice: Vec<f32> = (0..g * g).map(|_| rng.uniform() as f32).collect();
        let scale = cells as f32 / n as f32;
        for r in 0..n {
            let fy = r as f32 * scale;
            let (y0, ty) = (fy as usize, fy.fract());
            let sy = ty * ty * (3.0 - 2.0 * ty);
            for c in 0..n {
                let fx = c as f32 * scale;
                let (x0, tx) = (fx as usize, fx.fract());
                let sx = tx * tx * (3.0 - 2.0 * tx);
                let a = lattice[y0 * g + x0];
                let b = lattice[y0 * g + x0 + 1];
                let cc = lattice[(y0 + 1) * g + x0];
                let d = lattice[(y0 + 1) * g + x0 + 1];
                let top = a + (b - a) * sx;
                let bot = cc + (d - cc) * sx;
                out[r * n + c] += amp * (top + (bot - top) * sy);
            }
        }
        total += amp;
        amp *= 0.5;
        cells *= 2;
    }
    out.iter_mut().for_each(|v| *v /= total);
    out
}

/// Box blur of radius `r` (a (2r+1)² mean, clipped at the border) via a summed-area table.
pub fn box_blur(n: usize, src: &[f32], r: usize) -> Vec<f32> {
    let w = n + 1;
    let mut sat = vec![0f64; w * w];
    for y in 0..n {
        let mut row = 0f64;
        for x in 0..n {
            row += src[y * n + x] as f64;
            sat[(y + 1) * w + x + 1] = sat[y * w + x + 1] + row;
        }
    }
    let mut out = vec![0f32; n * n];
    for y in 0..n {
        let (y0, y1) = (y.saturating_sub(r), (y + r + 1).min(n));
        for x in 0..n {
            let (x0, x1) = (x.saturating_sub(r), (x + r + 1).min(n));
            let s = sat[y1 * w + x1] - sat[y0 * w + x1] - sat[y1 * w + x0] + sat[y0 * w + x0];
            out[y * n + x] = (s / ((y1 - y0) * (x1 - x0)) as f64) as f32;
        }
    }
    out
}

/// Generates one map of `size`² cells from `seed`.
pub fn generate(size: usize, seed: u64) -> Terrain {
    let n = size;
    let mut rng = Rng(seed ^ 0x7E44_A1B5);
    let scale = (n / 32).max(2);
    let elevation = value_noise(n, scale, 4, &mut rng);
    let forest = value_noise(n, scale * 2, 3, &mut rng);
    // classes
    let mut class = vec![3u8; n * n]; // 0 road 1 trees 2 water 3 grass 4 building
    let water_level = 0.30;
    for i in 0..n * n {
        if elevation[i] < water_level {
            class[i] = 2;
        } else if forest[i] > 0.58 {
            class[i] = 1;
        }
    }
    // roads: random walks with inertia between opposite borders, 1–2 cells wide
    let n_roads = 2 + n / 96;
    let mut road_cells = Vec::new();
    for k in 0..n_roads {
        let horizontal = k % 2 == 0;
        let mut pos = (0.15 + 0.7 * rng.uniform()) * n as f64;
        let mut heading = 0.0f64;
        let width = 1 + (rng.below(2));
        for t in 0..n {
            heading = (heading + 0.08 * rng.normal()).clamp(-0.8, 0.8);
            pos = (pos + heading).clamp(1.0, n as f64 - 3.0);
            for wdt in 0..width {
                let p = pos as usize + wdt;
                let (r, c) = if horizontal { (p, t) } else { (t, p) };
                let i = r * n + c;
                class[i] = 0; // roads bridge water
                road_cells.push(i);
            }
        }
    }
    // buildings: small blocks beside roads
    let n_buildings = n * n / 900;
    for _ in 0..n_buildings {
        let i = road_cells[rng.below(road_cells.len())];
        let (r, c) = ((i / n) as isize, (i % n) as isize);
        let (dr, dc) = (rng.below(7) as isize - 3, rng.below(7) as isize - 3);
        let (h, w) = (2 + rng.below(3) as isize, 2 + rng.below(3) as isize);
        let (r0, c0) = (r + dr + dr.signum() * 2, c + dc + dc.signum() * 2);
        for y in r0..r0 + h {
            for x in c0..c0 + w {
                if y >= 0 && x >= 0 && (y as usize) < n && (x as usize) < n {
                    let j = y as usize * n + x as usize;
                    if class[j] == 3 || class[j] == 1 {
                        class[j] = 4;
                    }
                }
            }
        }
    }
    // slope: gradient magnitude of the elevation, normalised
    let mut slope = vec![0f32; n * n];
    let mut smax = 1e-12f32;
    for r in 0..n {
        for c in 0..n {
            let e = |rr: usize, cc: usize| elevation[rr.min(n - 1) * n + cc.min(n - 1)];
            let gx = e(r, c + 1) - e(r, c.saturating_sub(1));
            let gy = e(r + 1, c) - e(r.saturating_sub(1), c);
            let s = (gx * gx + gy * gy).sqrt();
            slope[r * n + c] = s;
            smax = smax.max(s);
        }
    }
    slope.iter_mut().for_each(|s| *s /= smax);
    let indicator = |k: u8| -> Vec<f32> { class.iter().map(|&c| (c == k) as u8 as f32).collect() };
    let road = indicator(0);
    let trees = indicator(1);
    let water = indicator(2);
    let grass = indicator(3);
    let radius = (n / 64).clamp(2, 8);
    let near_road = box_blur(n, &road, radius);
    let near_trees = box_blur(n, &trees, radius);
    let near_water = box_blur(n, &water, radius);
    let d = FEATURE_NAMES.len();
    let mut features = vec![0f32; n * n * d];
    for i in 0..n * n {
        let f = &mut features[i * d..(i + 1) * d];
        f[layer::ROAD] = road[i];
        f[layer::TREES] = trees[i];
        f[layer::WATER] = water[i];
        f[layer::GRASS] = grass[i];
        f[layer::SLOPE] = slope[i];
        f[layer::NEAR_ROAD] = near_road[i].min(1.0);
        f[layer::NEAR_TREES] = near_trees[i].min(1.0);
        f[layer::NEAR_WATER] = near_water[i].min(1.0);
    }
    Terrain {
        size: n,
        features,
        blocked: class.iter().map(|&c| c == 4).collect(),
    }
}
