//! Synthetic road networks with a hidden driver (`mmp gen graph`): a perturbed planar street
//! grid with arterials, one-way streets and several road classes, and routes of a driver
//! whose cost is **not** linear in the edge features — the data of DESIGN §2b with a known
//! answer.
//!
//! **The network.** `side = ⌈√nodes⌉`; node (r, c) sits near (0.1·c, 0.1·(side − 1 − r)) km
//! (jittered by up to ±20 m). Neighbours along rows and columns are joined. Every tenth row
//! and column and the border are primary roads (two-way, 2–3 lanes, 50–70 km/h), every
//! fifth the others secondary (two-way, 2 lanes, 40–50 km/h), the rest residential (1
//! lane, 25–35 km/h; 40 % of the residential streets one-way, in a random direction). Each
//! street has its own speed; an edge's length is its straight-line length times a
//! curvature factor in [1, 1.1]. The network is strongly connected: every street leads to
//! the border, and the primary roads form a two-way grid that reaches every street's
//! upstream end.
//!
//! **Edge features** ([`ROAD_FEATURES`], all ≥ 0): `length_km`, `time_min` (length / speed),
//! the class indicators `primary`, `secondary`, `residential`, and `lanes`.
//!
//! **The driver** ([`driver_cost`]): c(e) = time·(1 + 0.8·residential) + 0.08·(1 +
//! [lanes = 1]) minutes — residential streets feel 80 % slower, and every intersection costs
//! 5 s, twice on one-lane streets. The product time × residential is outside the span of
//! the features, so a linear model can only approximate it (LEARCH's trees can split on
//! it). Routes are the driver's cheapest between random pairs of nodes whose straight-line
//! distance is 20–60 % of the network's side.

use crate::data::{GraphDataset, GraphRecord};
use crate::learn::GraphMap;
use crate::plan::{Graph, GraphPlanner, GraphSearch, PlanError};
use crate::resources::RequestError;
use crate::rng::Rng;
use rayon::prelude::*;
use std::sync::Arc;

/// The edge features of a generated network, in order.
pub const ROAD_FEATURES: [&str; 6] = [
    "length_km",
    "time_min",
    "primary",
    "secondary",
    "residential",
    "lanes",
];

/// The hidden driver's cost of an edge (minutes-equivalent) from its [`ROAD_FEATURES`]:
/// time·(1 + 0.8·residential) + 0.08·(1 + [lanes = 1]).
pub fn driver_cost(phi: &[f64]) -> f64 {
    let (time, residential, lanes) = (phi[1], phi[4], phi[5]);
    let one_lane = if lanes <= 1.0 { 1.0 } else { 0.0 };
    time * (1.0 + 0.8 * residential) + 0.08 * (1.0 + one_lane)
}

/// What `mmp gen graph` generates.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSynth {
    /// About how many nodes (rounded up to a square street grid).
    pub nodes: usize,
    /// Training routes.
    pub routes: usize,
    /// Held-out routes (other trips on the same network).
    pub test_routes: usize,
    /// Seed of the network and the trips.
    pub seed: u64,
}

impl Default for RoadSynth {
    fn default() -> Self {
        RoadSynth {
            nodes: 10_000,
            routes: 100,
            test_routes: 100,
            seed: 1,
        }
    }
}

/// The network's street grid side for about `nodes` nodes.
fn side_of(nodes: usize) -> usize {
    ((nodes as f64).sqrt().ceil() as usize).max(4)
}

impl RoadSynth {
    /// About how many bytes generating the network and its routes needs: per edge (about
    /// 3.6 per node) its 6 features, true cost, ends and compressed-row entry; per node its
    /// coordinates and a search label per worker thread.
    pub fn memory_bytes(&self) -> u64 {
        let side = side_of(self.nodes) as u64;
        let n = side.saturating_mul(side);
        let e = n.saturating_mul(4);
        let threads = rayon::current_num_threads() as u64;
        e.saturating_mul(6 * 8 + 8 + 16 + 12)
            .saturating_add(n.saturating_mul(16 + 8 + 16 * threads))
    }

    /// Checks the settings before any work: at least 16 nodes, at least one training
    /// route, and that the network fits in the available memory.
    pub fn check(&self) -> Result<(), RequestError> {
        if self.nodes < 16 {
            return Err(RequestError::new(
                "nodes",
                self.nodes,
                "is too small (at least 16)",
            ));
        }
        if self.routes == 0 {
            return Err(RequestError::new("routes", 0, "give at least 1"));
        }
        crate::resources::check_request("nodes", self.nodes, self.memory_bytes())
    }

    /// The network alone: its graph with coordinates and [`ROAD_FEATURES`], and the
    /// driver's cost of every edge.
    pub fn network(&self) -> (Arc<GraphMap>, Vec<f64>) {
        let side = side_of(self.nodes);
        let mut rng = Rng(self.seed ^ 0x005E_ED0F_0AD5);
        let id = |r: usize, c: usize| r * side + c;
        let coords: Vec<[f64; 2]> = (0..side * side)
            .map(|v| {
                let (r, c) = (v / side, v % side);
                [
                    0.1 * c as f64 + 0.04 * (rng.uniform() - 0.5),
                    0.1 * (side - 1 - r) as f64 + 0.04 * (rng.uniform() - 0.5),
                ]
            })
            .collect();
        // one street per row (index 0..side) and per column (side..2·side)
        #[derive(Clone, Copy)]
        struct Street {
            class: usize, // 0 primary, 1 secondary, 2 residential
            speed: f64,   // km/h
            lanes: f64,
            one_way: Option<bool>, // Some(true): only towards increasing index
        }
        let street = |k: usize, rng: &mut Rng| {
            let class = if k == 0 || k == side - 1 || k % 10 == 0 {
                0
            } else if k % 5 == 0 {
                1
            } else {
                2
            };
            let (speed, lanes) = match class {
                0 => (50.0 + 20.0 * rng.uniform(), 2.0 + rng.below(2) as f64),
                1 => (40.0 + 10.0 * rng.uniform(), 2.0),
                _ => (25.0 + 10.0 * rng.uniform(), 1.0),
            };
            let one_way = (class == 2 && rng.uniform() < 0.4).then(|| rng.below(2) == 0);
            Street {
                class,
                speed,
                lanes,
                one_way,
            }
        };
        let streets: Vec<Street> = (0..2 * side).map(|k| street(k % side, &mut rng)).collect();
        let mut edges = Vec::with_capacity(4 * side * side);
        let mut features = Vec::with_capacity(4 * side * side * ROAD_FEATURES.len());
        let mut push = |u: usize, v: usize, s: &Street, rng: &mut Rng| {
            let (p, q) = (coords[u], coords[v]);
            let length = (p[0] - q[0]).hypot(p[1] - q[1]) * (1.0 + 0.1 * rng.uniform());
            edges.push((u, v));
            let mut class = [0.0; 3];
            class[s.class] = 1.0;
            features.extend_from_slice(&[
                length,
                length / s.speed * 60.0,
                class[0],
                class[1],
                class[2],
                s.lanes,
            ]);
        };
        for r in 0..side {
            for c in 0..side {
                // along the row r (street r) to the east, along the column c (street side + c)
                // to the south
                for (next, s) in [
                    ((c + 1 < side).then(|| id(r, c + 1)), &streets[r]),
                    ((r + 1 < side).then(|| id(r + 1, c)), &streets[side + c]),
                ] {
                    let Some(v) = next else { continue };
                    let u = id(r, c);
                    match s.one_way {
                        Some(true) => push(u, v, s, &mut rng),
                        Some(false) => push(v, u, s, &mut rng),
                        None => {
                            push(u, v, s, &mut rng);
                            push(v, u, s, &mut rng);
                        }
                    }
                }
            }
        }
        let graph = Graph::new(side * side, &edges)
            .and_then(|g| g.with_coordinates(coords))
            .expect("a generated network is a valid graph");
        let d = ROAD_FEATURES.len();
        let map = GraphMap::new(graph, d, features).expect("generated features are ≥ 0");
        let truth = (0..map.graph().n_edges())
            .map(|e| driver_cost(map.edge_features(e)))
            .collect();
        (Arc::new(map), truth)
    }

    /// The training and held-out datasets: the same network (shared), `routes` and
    /// `test_routes` trips of the driver between different random pairs. Checks first
    /// ([`RoadSynth::check`]); planning errors cannot happen on a generated network, but are
    /// returned rather than hidden.
    pub fn generate(&self) -> Result<(GraphDataset, GraphDataset), RoadSynthError> {
        self.check()?;
        let (map, truth) = self.network();
        let side = side_of(self.nodes);
        let trips = |n: usize, seed: u64| -> Result<Vec<Vec<usize>>, PlanError> {
            let mut rng = Rng(seed);
            let coords = map.graph().coordinates().expect("coordinates");
            let span = 0.1 * (side - 1) as f64;
            let pairs: Vec<(usize, usize)> = (0..n)
                .map(|_| loop {
                    let (s, t) = (rng.below(side * side), rng.below(side * side));
                    let (p, q) = (coords[s], coords[t]);
                    let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                    if (0.2 * span..=0.6 * span).contains(&d) {
                        break (s, t);
                    }
                })
                .collect();
            pairs
                .par_iter()
                .map_init(GraphSearch::default, |ws, &(s, t)| {
                    GraphPlanner::new(map.graph())
                        .shortest_path_guided(&truth, s, t, ws)
                        .map(|p| p.edges)
                })
                .collect()
        };
        let record = |routes| GraphRecord {
            map: map.clone(),
            routes,
            waypoints: Vec::new(),
            weight: 1.0,
            true_cost: Some(truth.clone()),
        };
        let names: Vec<String> = ROAD_FEATURES.iter().map(|s| s.to_string()).collect();
        let train = record(trips(self.routes, self.seed.wrapping_mul(7919) + 1)?);
        let test = record(trips(self.test_routes, self.seed.wrapping_mul(7919) + 2)?);
        let dataset = |rec| {
            GraphDataset::new(names.clone(), vec![rec])
                .map_err(|e| RoadSynthError::Invalid(e.to_string()))
        };
        Ok((dataset(train)?, dataset(test)?))
    }
}

/// Why generating a road network failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RoadSynthError {
    /// Settings out of range, or too large for the memory.
    #[error(transparent)]
    Request(#[from] RequestError),
    /// A trip could not be planned.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The generated dataset failed its own checks (a bug).
    #[error("generated dataset: {0}")]
    Invalid(String),
}
