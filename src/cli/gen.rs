//! `mmp gen tabular|nav|graph|objectworld`: synthetic datasets with known answers.

use anyhow::{Context, Result};
use mmp::nav::{Behaviour, NavSynth};
use mmp::synth::{tabular_gridworlds, TabularSynth};
use std::path::PathBuf;

#[derive(clap::Subcommand, Debug, Clone)]
pub enum GenCommand {
    /// Overhead-map-like terrain with expert paths: DIR/train and DIR/test grid datasets
    /// (mmp-grid/1 with true costs for scoring).
    Nav {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Map side in cells.
        #[arg(long, default_value_t = 128)]
        size: usize,
        /// Training maps.
        #[arg(long, default_value_t = 2)]
        maps: usize,
        /// Expert paths per map.
        #[arg(long, default_value_t = 4)]
        paths: usize,
        /// Held-out maps (default: as many as --maps).
        #[arg(long)]
        test_maps: Option<usize>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Behaviour: roads (keeps to roads), trees (hides in the trees) or nonlinear (a true
        /// cost outside the span of the features).
        #[arg(long, value_enum, default_value = "roads")]
        expert: Behaviour,
        /// σ of the expert's log-normal cost noise (0: a perfect expert).
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.0)]
        noise: f64,
        /// Give the training demonstrations as waypoints every K cells (start and goal
        /// included) instead of full paths; the held-out maps keep their paths.
        #[arg(long, value_name = "K")]
        waypoints: Option<usize>,
    },
    /// A synthetic road network (a perturbed street grid with arterials, one-way streets and
    /// road classes) with routes of a hidden driver whose cost is not linear in the edge
    /// features: DIR/train and DIR/test graph datasets (mmp-graph/1, the same network, other
    /// trips, true costs for scoring).
    Graph {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// About how many nodes (rounded up to a square street grid).
        #[arg(long, default_value_t = 10_000)]
        nodes: usize,
        /// Training routes.
        #[arg(long, default_value_t = 100)]
        routes: usize,
        /// Held-out routes (default: as many as --routes).
        #[arg(long)]
        test_routes: Option<usize>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Give the training routes as waypoints every K nodes (start and goal included)
        /// instead of full routes; the held-out routes stay full.
        #[arg(long, value_name = "K")]
        waypoints: Option<usize>,
    },
    /// Stochastic grid worlds with demos of the optimal policy for a hidden linear reward
    /// (written as one mmp-tabular/1 file; the hidden weights go to FILE.truth.json).
    Tabular {
        /// Output dataset file.
        #[arg(long)]
        out: PathBuf,
        /// Grid side (states = size²).
        #[arg(long, default_value_t = 5)]
        size: usize,
        /// Number of examples (each its own random feature map).
        #[arg(long, default_value_t = 3)]
        examples: usize,
        /// Feature dimension.
        #[arg(long, default_value_t = 4)]
        dim: usize,
        /// Slip probability.
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.3)]
        slip: f64,
        /// Discount.
        #[arg(long, allow_negative_numbers = true, default_value_t = 0.9)]
        discount: f64,
        /// Demonstrations per example.
        #[arg(long, default_value_t = 8)]
        demos: usize,
        /// Steps per demonstration (keep γ^len small: truncated demos bias μ).
        #[arg(long, default_value_t = 60)]
        demo_len: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Levine et al.'s objectworld (stochastic N×N grid, coloured objects, discount 0.9)
    /// with demonstrations of its optimal policy from random starts, as one mmp-tabular/1
    /// file. Short demonstrations need `mmp train --horizon DEMO_LEN`.
    Objectworld {
        /// Output dataset file.
        #[arg(long)]
        out: PathBuf,
        /// Grid side (states = size²).
        #[arg(long, default_value_t = 32)]
        size: usize,
        /// Demonstrations.
        #[arg(long, default_value_t = 16)]
        demos: usize,
        /// Steps per demonstration.
        #[arg(long, default_value_t = 8)]
        demo_len: usize,
        /// Features: continuous (distances to the nearest object of each colour) or discrete.
        #[arg(long, value_enum, default_value = "continuous")]
        features: mmp::objectworld::FeatureKind,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

/// Writes `out/train/manifest.json` and `out/test/manifest.json` with their arrays.
pub fn write_split(
    out: &std::path::Path,
    train: &mmp::data::GridDataset,
    test: &mmp::data::GridDataset,
) -> Result<(PathBuf, PathBuf)> {
    let (tr, te) = (out.join("train"), out.join("test"));
    for d in [&tr, &te] {
        std::fs::create_dir_all(d).with_context(|| format!("{}: cannot create", d.display()))?;
    }
    let (trm, tem) = (tr.join("manifest.json"), te.join("manifest.json"));
    mmp::io::grid::write_grid(&trm, train)?;
    mmp::io::grid::write_grid(&tem, test)?;
    Ok((trm, tem))
}

pub fn run(cmd: &GenCommand) -> Result<()> {
    match cmd {
        GenCommand::Nav {
            out,
            size,
            maps,
            paths,
            test_maps,
            seed,
            expert,
            noise,
            waypoints,
        } => {
            if *waypoints == Some(0) {
                anyhow::bail!("--waypoints 0: give a spacing of at least 1 cell");
            }
            let s = NavSynth {
                size: *size,
                maps: *maps,
                paths: *paths,
                seed: *seed,
                behaviour: *expert,
                noise: *noise,
            };
            let (train, test) = mmp::nav::generate_split(&s, test_maps.unwrap_or(*maps))?;
            let train = match waypoints {
                Some(k) => train.sparsified(*k),
                None => train,
            };
            let (a, b) = write_split(out, &train, &test)?;
            println!("wrote {} and {}", a.display(), b.display());
            Ok(())
        }
        GenCommand::Graph {
            out,
            nodes,
            routes,
            test_routes,
            seed,
            waypoints,
        } => {
            if *waypoints == Some(0) {
                anyhow::bail!("--waypoints 0: give a spacing of at least 1 node");
            }
            let s = mmp::roads::RoadSynth {
                nodes: *nodes,
                routes: *routes,
                test_routes: test_routes.unwrap_or(*routes),
                seed: *seed,
            };
            s.check()?;
            let (a, b) = (out.join("train"), out.join("test"));
            for dir in [&a, &b] {
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
            }
            let (train, test) = s.generate()?;
            let train = match waypoints {
                Some(k) => train.sparsified(*k),
                None => train,
            };
            let (a, b) = (a.join("manifest.json"), b.join("manifest.json"));
            mmp::io::graph::write_graph_dataset(&a, &train)?;
            mmp::io::graph::write_graph_dataset(&b, &test)?;
            let g = train.graphs[0].map.graph();
            println!(
                "wrote {} ({} routes) and {} ({} routes): {} nodes, {} edges",
                a.display(),
                s.routes,
                b.display(),
                s.test_routes,
                g.n_nodes(),
                g.n_edges()
            );
            Ok(())
        }
        GenCommand::Tabular {
            out,
            size,
            examples,
            dim,
            slip,
            discount,
            demos,
            demo_len,
            seed,
        } => {
            let synth = TabularSynth {
                size: *size,
                examples: *examples,
                dim: *dim,
                slip: *slip,
                discount: *discount,
                demos_per_example: *demos,
                demo_len: *demo_len,
                seed: *seed,
            };
            synth.check()?;
            mmp::io::check_writable(out)?;
            let (ds, w) = tabular_gridworlds(&synth);
            mmp::io::tabular::write_tabular(out, &ds)?;
            let truth = out.with_extension("truth.json");
            mmp::io::write_json(&truth, &serde_json::json!({"true_weights": w}))?;
            println!(
                "wrote {} ({} examples) and {}",
                out.display(),
                examples,
                truth.display()
            );
            Ok(())
        }
        GenCommand::Objectworld {
            out,
            size,
            demos,
            demo_len,
            features,
            seed,
        } => {
            let synth = mmp::objectworld::DatasetSynth {
                size: *size,
                demos: *demos,
                demo_len: *demo_len,
                features: *features,
                seed: *seed,
            };
            synth.check()?;
            mmp::io::check_writable(out)?;
            let ds = synth.generate()?;
            mmp::io::tabular::write_tabular(out, &ds)?;
            println!(
                "wrote {} ({}² objectworld, {demos} demonstrations of {demo_len} steps)",
                out.display(),
                size
            );
            Ok(())
        }
    }
}
