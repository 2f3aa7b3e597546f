#![warn(missing_docs)]
//! # mmp — Maximum Margin Planning
//!
//! Learn the cost (reward) function of a planner from expert demonstrations by Maximum Margin
//! Planning (Ratliff, Bagnell & Zinkevich, ICML 2006), then plan with it in new environments.
//!
//! * [`mdp`] — the MDP model (sparse transitions over state-action rows), features, grid worlds.
//! * [`plan`] — the planning oracle: value iteration, visitation frequencies, Dijkstra/A* on
//!   deterministic MDPs and an implicit-grid shortest-path planner. No I/O.
//! * [`learn`] — the max-margin objective, the subgradient learner, the QP learner and the bundle (cutting-plane) learner, the default; for
//!   comparison, maximum causal entropy IRL and Abbeel & Ng's projection method.
//! * [`data`] — in-memory datasets and their conversion into learner examples; [`model`] — the
//!   model file.
//! * [`nav`] — 2-D navigation: terrain generation, experts, evaluation; [`objectworld`] — the
//!   objectworld benchmark; [`synth`] — seeded synthetic tabular problems; [`roads`] —
//!   synthetic road networks with a hidden driver (routes on graphs, DESIGN §2b).
//! * [`io`] — dataset, model and `.npy` files; PNG pictures; [`render`] — the pictures.
//! * [`train`] — the training pipeline as one call (dataset → learner → model);
//!   [`select`] — choosing λ by cross-validation.
//!
//! Train on a grid dataset, save the model, and plan on a map it has not seen:
//!
//! ```
//! use mmp::learn::Silent;
//! use mmp::train::{read_dataset, train, TrainConfig};
//!
//! let data = read_dataset("examples/nav/train/manifest.json".as_ref())?;
//! let trained = train(&data, &TrainConfig::default(), &mut Silent)?;
//! let out = std::env::temp_dir().join("mmp-doc-model.json");
//! trained.model.write(&out)?;
//!
//! let model = mmp::model::Model::read(&out)?;
//! let map = mmp::io::grid::read_map(
//!     "examples/nav/test/map0.npy".as_ref(),
//!     Some("examples/nav/test/map0_blocked.npy".as_ref()),
//!     None,
//! )?;
//! let path = model.plan(&map, (27, 7), (9, 9))?;
//! assert_eq!(path.cells.first(), Some(&(27, 7)));
//! assert!(trained.model.training.relative_gap.unwrap() <= 1e-6);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Definitions (objective, flows, losses, positivity) follow `docs/DESIGN.md`; the code map and its
//! invariants are in `ARCHITECTURE.md`.

pub mod data;
pub mod eval;
pub mod highway;
pub mod io;
pub mod learn;
pub mod mdp;
pub mod mem;
pub mod model;
pub mod names;
pub mod nav;
pub mod objectworld;
pub mod plan;
pub mod render;
pub mod report;
pub mod resources;
pub mod rng;
pub mod roads;
pub mod select;
pub mod synth;
pub mod train;
