//! Train a grid cost model from expert paths, save it, and plan on a map it has not seen.
//!
//! `cargo run --release --example train_grid`

use mmp::learn::Silent;
use mmp::train::{read_dataset, train, TrainConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // a grid manifest: feature maps (.npy) with expert paths on them
    let data = read_dataset("examples/nav/train/manifest.json".as_ref())?;
    // the defaults of `mmp train`: the bundle learner, λ = 0.01, state loss
    let trained = train(&data, &TrainConfig::default(), &mut Silent)?;
    let model = trained.model;
    println!(
        "objective {:.4}, certified gap {:.1e}, bias {:.3}, weights {:?}",
        model.objective,
        model.training.gap.unwrap_or(f64::NAN),
        model.bias(),
        model.weights()
    );
    let out = std::env::temp_dir().join("mmp-grid-model.json");
    model.write(&out)?;

    // plan on the held-out map with the saved model
    let model = mmp::model::Model::read(&out)?;
    let map = mmp::io::grid::read_map(
        "examples/nav/test/map0.npy".as_ref(),
        Some("examples/nav/test/map0_blocked.npy".as_ref()),
        None,
    )?;
    let path = model.plan(&map, (27, 7), (9, 9))?;
    println!(
        "planned {} cells at cost {:.2}; model written to {}",
        path.cells.len(),
        path.cost,
        out.display()
    );
    Ok(())
}
