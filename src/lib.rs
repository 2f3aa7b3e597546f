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
//!   objectworld benchmark; [`synth`] — seeded synthetic tabular problems.
//! * [`io`] — dataset, model and `.npy` files; PNG pictures; [`render`] — the pictures.
//!
//! Definitions (objective, flows, losses, positivity) follow `docs/DESIGN.md`; the code map and its
//! invariants are in `ARCHITECTURE.md`.

pub mod data;
pub mod highway;
pub mod io;
pub mod learn;
pub mod mdp;
pub mod model;
pub mod nav;
pub mod objectworld;
pub mod plan;
pub mod render;
pub mod resources;
pub mod select;
pub mod synth;
pub mod train;
