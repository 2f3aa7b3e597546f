//! 2-D navigation (DESIGN §2): generated terrain, experts with hidden costs, datasets, and
//! evaluation of learned cost maps on held-out maps.

#[cfg(feature = "plots")]
pub mod demo;
pub mod experiments;
pub mod interactive;
pub mod terrain;

use crate::data::{GridDataset, GridRecord};
use crate::learn::GridMap;
use crate::plan::{Connectivity, GridPlanner, GridSearch, PlanError};
use crate::rng::Rng;
use rayon::prelude::*;
use std::sync::Arc;
use terrain::{generate, Terrain, FEATURE_NAMES};

/// The demonstrator's preferences: its hidden cost is `bias + w·φ` over the terrain layers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Behaviour {
    /// Keeps to roads; avoids water, trees and steep ground.
    Roads,
    /// Hides in the trees; avoids roads and open grass.
    Trees,
    /// A cost outside the span of the features (for nonlinear learners): water 15, grass 3,
    /// trees cheap on flat ground but 25 where the slope exceeds 0.35, roads 1 unless near
    /// water (then 6).
    Nonlinear,
}

crate::names::named_enum!(Behaviour, "expert", {
    Roads => "roads",
    Trees => "trees",
    Nonlinear => "nonlinear",
});

impl Behaviour {
    /// θ = (bias, w) of the hidden true cost, in the layer order of [`FEATURE_NAMES`]
    /// (`None` for the nonlinear behaviour).
    pub fn true_theta(self) -> Option<Vec<f64>> {
        Some(match self {
            //                 bias road trees water grass slope nroad ntrees nwater
            Behaviour::Roads => vec![1.0, 0.0, 5.0, 15.0, 2.0, 3.0, 0.0, 0.0, 1.0],
            Behaviour::Trees => vec![1.0, 6.0, 0.0, 15.0, 4.0, 2.0, 3.0, 0.0, 0.0],
            Behaviour::Nonlinear => return None,
        })
    }
}

/// Settings of [`generate_dataset`].
#[derive(Debug, Clone, PartialEq)]
pub struct NavSynth {
    /// Map side in cells.
    pub size: usize,
    /// Maps.
    pub maps: usize,
    /// Expert paths per map.
    pub paths: usize,
    /// Seed of the terrain and the queries.
    pub seed: u64,
    /// The expert's behaviour.
    pub behaviour: Behaviour,
    /// σ of the expert's multiplicative log-normal cost noise (0: a perfect expert).
    pub noise: f64,
}

impl Default for NavSynth {
    fn default() -> Self {
        NavSynth {
            size: 128,
            maps: 2,
            paths: 4,
            seed: 1,
            behaviour: Behaviour::Roads,
            noise: 0.0,
        }
    }
}

impl NavSynth {
    /// About how many bytes generating `self.maps + extra_maps` maps needs: per stored cell
    /// 8 f32 features, an f64 true cost and a blocked flag, plus the generator's and the
    /// planner's scratch for one map at a time.
    pub fn memory_bytes(&self, extra_maps: usize) -> u64 {
        let cells = (self.size as u64).saturating_mul(self.size as u64);
        let maps = (self.maps + extra_maps) as u64;
        cells.saturating_mul(41).saturating_mul(maps) + cells.saturating_mul(200)
    }

    /// Checks the settings before any work: size ≥ 16, at least one map and path, noise
    /// finite and ≥ 0, and that `self.maps + extra_maps` maps fit in the available memory.
    pub fn check(&self, extra_maps: usize) -> Result<(), crate::resources::RequestError> {
        use crate::resources::RequestError;
        if self.size < 16 {
            return Err(RequestError::new(
                "size",
                self.size,
                "is too small (at least 16)",
            ));
        }
        if self.maps == 0 {
            return Err(RequestError::new("maps", 0, "give at least 1"));
        }
        if self.paths == 0 {
            return Err(RequestError::new("paths", 0, "give at least 1"));
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return Err(RequestError::new(
                "noise",
                self.noise,
                "must be finite and ≥ 0",
            ));
        }
        crate::resources::check_request("size", self.size, self.memory_bytes(extra_maps))
    }
}

/// The true cost map of a behaviour on a terrain (+∞ on blocked cells).
pub fn true_cost(t: &Terrain, behaviour: Behaviour) -> Vec<f64> {
    let map = t.to_map();
    match behaviour.true_theta() {
        Some(theta) => map.cost_map(&theta),
        None => {
            use terrain::layer::*;
            (0..map.rows() * map.cols())
                .map(|x| {
                    if map.is_blocked(x) {
                        return f64::INFINITY;
                    }
                    let f = map.cell(x);
                    if f[WATER] > 0.5 {
                        15.0
                    } else if f[ROAD] > 0.5 {
                        if f[NEAR_WATER] > 0.05 {
                            6.0
                        } else {
                            1.0
                        }
                    } else if f[TREES] > 0.5 {
                        if f[SLOPE] > 0.35 {
                            25.0
                        } else {
                            1.5
                        }
                    } else {
                        3.0
                    }
                })
                .collect()
        }
    }
}

/// Smooth unit-variance noise field (blurred Gaussian noise).
fn noise_field(n: usize, rng: &mut Rng) -> Vec<f32> {
    let white: Vec<f32> = (0..n * n).map(|_| rng.normal() as f32).collect();
    let r = 2;
    let blurred = terrain::box_blur(n, &white, r);
    let k = (2 * r + 1) as f32;
    blurred.into_iter().map(|v| v * k).collect()
}

/// Start/goal pairs at least `size/2` apart (Euclidean), on free cells.
fn endpoints(t: &Terrain, count: usize, rng: &mut Rng) -> Vec<((usize, usize), (usize, usize))> {
    (0..count)
        .map(|_| far_pair(t.size, t.size, &|x| t.blocked[x], &|_, _| true, rng))
        .collect()
}

/// A random pair of free cells of a `rows × cols` map at least half its shorter side apart
/// (Euclidean) with `joined(a, b)` (cell indices; e.g. in one connected component), or the
/// last joined pair drawn when 200 tries find none far enough (the first pair when none is
/// joined). With `joined` always true the draws do not depend on it.
pub(crate) fn far_pair(
    rows: usize,
    cols: usize,
    blocked: &dyn Fn(usize) -> bool,
    joined: &dyn Fn(usize, usize) -> bool,
    rng: &mut Rng,
) -> ((usize, usize), (usize, usize)) {
    let free = |rng: &mut Rng| loop {
        let x = rng.below(rows * cols);
        if !blocked(x) {
            return (x / cols, x % cols);
        }
    };
    let index = |c: (usize, usize)| c.0 * cols + c.1;
    let far = 0.5 * rows.min(cols) as f64;
    let mut best = (free(rng), free(rng));
    for _ in 0..200 {
        let (a, b) = (free(rng), free(rng));
        if !joined(index(a), index(b)) {
            continue;
        }
        let d = ((a.0 as f64 - b.0 as f64).powi(2) + (a.1 as f64 - b.1 as f64).powi(2)).sqrt();
        best = (a, b);
        if d >= far {
            break;
        }
    }
    best
}

/// Generates `maps` terrains with `paths` expert demonstrations each; the expert plans
/// optimally under its (optionally noisy) hidden cost. The true cost is stored per map for
/// evaluation. Map k uses terrain seed `seed·1000 + k`.
pub fn generate_dataset(s: &NavSynth) -> Result<GridDataset, PlanError> {
    let records = (0..s.maps)
        .into_par_iter()
        .map(|k| {
            let t = generate(s.size, s.seed.wrapping_mul(1000).wrapping_add(k as u64));
            let truth = true_cost(&t, s.behaviour);
            let mut rng = Rng(s.seed ^ (k as u64).wrapping_mul(0x51_7CC1_B727_220A));
            let expert_cost: Vec<f64> = if s.noise > 0.0 {
                let z = noise_field(s.size, &mut rng);
                truth
                    .iter()
                    .zip(&z)
                    .map(|(c, z)| c * (s.noise * *z as f64).exp())
                    .collect()
            } else {
                truth.clone()
            };
            let planner = GridPlanner::new(s.size, s.size);
            let mut ws = GridSearch::new(s.size * s.size);
            let mut paths = Vec::with_capacity(s.paths);
            for (a, b) in endpoints(&t, s.paths, &mut rng) {
                let p = planner.shortest_path(&expert_cost, a, b, &mut ws)?;
                paths.push(p.cells);
            }
            Ok(GridRecord {
                map: Arc::new(t.to_map()),
                paths,
                waypoints: Vec::new(),
                weight: 1.0,
                true_cost: Some(truth),
            })
        })
        .collect::<Result<Vec<_>, PlanError>>()?;
    Ok(GridDataset {
        feature_names: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        connectivity: Connectivity::Eight,
        maps: records,
    })
}

/// A training dataset of `s` and a held-out one of `test_maps` maps from another seed
/// (`s.seed + 7777`), as `mmp gen nav` and `mmp demo` make them. Checks `s` first.
pub fn generate_split(
    s: &NavSynth,
    test_maps: usize,
) -> Result<(GridDataset, GridDataset), GenerateError> {
    s.check(test_maps)?;
    let train = generate_dataset(s)?;
    let test = generate_dataset(&NavSynth {
        maps: test_maps.max(1),
        seed: s.seed.wrapping_add(7777),
        ..s.clone()
    })?;
    Ok((train, test))
}

/// Why generating navigation data failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GenerateError {
    #[error(transparent)]
    /// A request too large for this machine.
    Request(#[from] crate::resources::RequestError),
    #[error(transparent)]
    /// Planning an expert path failed.
    Plan(#[from] PlanError),
}

pub use crate::eval::{evaluate, evaluate_with, summarise, EvalError, EvalSummary, PathEval};

/// An overhead-map picture of a feature map. Maps with the generated terrain layers get
/// class colours (road grey, trees dark green, water blue, grass light green, buildings
/// black) shaded by slope; other maps show their first three layers as red, green, blue.
pub fn feature_image(map: &GridMap, names: &[String], scale: usize) -> crate::render::Canvas {
    use crate::render::Canvas;
    let standard =
        names.len() == FEATURE_NAMES.len() && names.iter().zip(FEATURE_NAMES).all(|(a, b)| a == b);
    let mut img = Canvas::new(map.cols() * scale, map.rows() * scale, [0, 0, 0]);
    for x in 0..map.rows() * map.cols() {
        let f = map.cell(x);
        let col: [u8; 3] = if map.is_blocked(x) {
            [30, 30, 30]
        } else if standard {
            use terrain::layer::*;
            let base: [f32; 3] = if f[ROAD] > 0.5 {
                [105.0, 95.0, 90.0]
            } else if f[WATER] > 0.5 {
                [60.0, 110.0, 200.0]
            } else if f[TREES] > 0.5 {
                [30.0, 100.0, 40.0]
            } else {
                [140.0, 190.0, 100.0]
            };
            let shade = 1.0 - 0.45 * f[SLOPE];
            [
                (base[0] * shade) as u8,
                (base[1] * shade) as u8,
                (base[2] * shade) as u8,
            ]
        } else {
            let g = |j: usize| (f.get(j).copied().unwrap_or(0.0).clamp(0.0, 1.0) * 255.0) as u8;
            [g(0), g(1), g(2)]
        };
        img.rect(
            ((x % map.cols()) * scale) as isize,
            ((x / map.cols()) * scale) as isize,
            scale,
            scale,
            col,
        );
    }
    img
}
