//! The paper's 2-D navigation experiment end to end (what `mmp demo` runs): generate terrain
//! and a road-loving expert's paths, train with `mmp train --select --nonnegative-weights`, evaluate on
//! held-out maps, learn two behaviours from one map, compare the bundle learner with the
//! subgradient method, and write pictures, `metrics.json`, `report.md`, `index.html`, the
//! model and the datasets into one folder.

mod metrics;
mod pictures;
pub mod report;

pub use metrics::{
    BehaviourMetrics, DatasetMetrics, DemoMetrics, HeldOutPoint, LearnerMetrics, TrainingMetrics,
};
pub use pictures::{features_figure, terrain_keys};

use super::experiments::{learning_curve, CurvePoint, ExperimentError};
use super::{evaluate, generate_split, summarise, Behaviour, EvalSummary};
use super::{GenerateError, NavSynth};
use crate::data::GridDataset;
use crate::eval::PathEval;
use crate::io::IoError;
use crate::learn::{Control, IterationRecord, Observer};
use crate::plan::PlanError;
use crate::render::figure::RenderError;
use crate::train::{
    train, Dataset, LearnerParams, SelectConfig, SubgradientOptions, TrainConfig, TrainError,
    Trained,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the demo is run on.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoConfig {
    /// Map side in cells.
    pub size: usize,
    /// Seed of the generated terrain and paths.
    pub seed: u64,
}

impl Default for DemoConfig {
    fn default() -> Self {
        DemoConfig { size: 128, seed: 1 }
    }
}

/// What the demo found and wrote.
#[derive(Debug, Clone)]
pub struct DemoOutcome {
    /// Held-out metrics of the main model.
    pub heldout: EvalSummary,
    /// Every file written (besides the datasets).
    pub files: Vec<PathBuf>,
    /// The folder of the generated datasets (`train/`, `test/`).
    pub data: PathBuf,
    /// Wall-clock seconds of the demo.
    pub seconds: f64,
}

/// Why the demo failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DemoError {
    #[error(transparent)]
    /// Generating the terrain failed.
    Generate(#[from] GenerateError),
    #[error(transparent)]
    /// Training failed.
    Train(#[from] TrainError),
    #[error(transparent)]
    /// An experiment failed.
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    /// Reading or writing a file failed.
    Io(#[from] IoError),
    #[error(transparent)]
    /// Drawing a picture failed.
    Render(#[from] RenderError),
    #[error(transparent)]
    /// Planning failed.
    Plan(#[from] PlanError),
    #[error("{path}: cannot create: {source}")]
    /// A folder could not be created.
    Create {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    #[error("{0}")]
    /// A step of the demo failed.
    Example(String),
}

/// Passes every record on and evaluates the iterate on the held-out maps every `every`
/// iterations (mean loss and cost ratio), for the "held-out along the way" history.
struct HeldOutTracker<'a> {
    inner: &'a mut dyn Observer,
    test: &'a GridDataset,
    every: usize,
    history: Vec<HeldOutPoint>,
}

impl Observer for HeldOutTracker<'_> {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        if r.iteration == 1 || r.iteration % self.every == 0 {
            if let Ok(e) = evaluate(self.test, r.weights) {
                let s = summarise(&e);
                self.history.push(HeldOutPoint {
                    iteration: r.iteration,
                    mean_loss: s.mean_loss,
                    mean_cost_ratio: s.mean_cost_ratio,
                });
            }
        }
        self.inner.observe(r)
    }
    fn poll(&mut self) -> Control {
        self.inner.poll()
    }
}

/// The demo's data: the generated datasets, written under `data/` of the output folder.
struct Data {
    train: GridDataset,
    test: GridDataset,
    folder: PathBuf,
    manifests: [PathBuf; 2],
}

/// Step 1: a road-loving expert, 2 training maps × 4 paths, 4 held-out maps × 4 paths,
/// generated in memory (refused before anything is created when it cannot fit).
fn generate_data(config: &DemoConfig, out: &Path) -> Result<Data, DemoError> {
    let synth = NavSynth {
        size: config.size,
        maps: 2,
        paths: 4,
        seed: config.seed,
        behaviour: Behaviour::Roads,
        noise: 0.0,
    };
    let (train, test) = generate_split(&synth, 4)?;
    let folder = out.join("data");
    let mut manifests = Vec::new();
    for (name, ds) in [("train", &train), ("test", &test)] {
        let dir = folder.join(name);
        std::fs::create_dir_all(&dir).map_err(|source| DemoError::Create {
            path: dir.clone(),
            source,
        })?;
        let m = dir.join("manifest.json");
        crate::io::grid::write_grid(&m, ds)?;
        manifests.push(m);
    }
    let manifests = [manifests[0].clone(), manifests[1].clone()];
    Ok(Data {
        train,
        test,
        folder,
        manifests,
    })
}

/// Step 2: train with `mmp train --select`'s defaults, evaluating the iterate on the
/// held-out maps along the way.
fn train_main(
    data: &Data,
    train_data: &Dataset,
    config: &TrainConfig,
    observer: &mut dyn Observer,
) -> Result<(Trained, Vec<HeldOutPoint>), DemoError> {
    let mut tracker = HeldOutTracker {
        inner: observer,
        test: &data.test,
        every: (config.learner.iterations() / 50).max(1),
        history: Vec::new(),
    };
    let trained = train(train_data, config, &mut tracker)?;
    Ok((trained, tracker.history))
}

/// Step 3: the main model's paths on the held-out maps, and its summaries on both sets.
fn evaluate_main(
    data: &Data,
    theta: &[f64],
) -> Result<(Vec<PathEval>, EvalSummary, EvalSummary), DemoError> {
    let eval_err = |e: crate::eval::EvalError| DemoError::Example(e.to_string());
    let evals = evaluate(&data.test, theta).map_err(eval_err)?;
    let heldout = summarise(&evals);
    let train = summarise(&evaluate(&data.train, theta).map_err(eval_err)?);
    Ok((evals, heldout, train))
}

/// Step 4: more demonstrations: 1, 2, 4 training paths, and the main model's 8.
fn more_demonstrations(
    data: &Data,
    lambda: f64,
    main: &Trained,
    heldout: &EvalSummary,
) -> Result<Vec<CurvePoint>, DemoError> {
    let mut curve = learning_curve(&data.train, &data.test, &[1, 2, 4], lambda)?;
    curve.push(CurvePoint {
        demonstrations: data.train.maps.iter().map(|m| m.paths.len()).sum(),
        lambda: main.model.lambda,
        mean_cost_ratio: heldout.mean_cost_ratio,
        mean_loss: heldout.mean_loss,
    });
    Ok(curve)
}

/// Step 7: the paper's subgradient method on the main model's λ and loss scale, for the
/// convergence comparison.
fn subgradient_comparison(
    train_data: &Dataset,
    main_config: &TrainConfig,
    main: &Trained,
    observer: &mut dyn Observer,
) -> Result<Trained, DemoError> {
    let config = TrainConfig {
        learner: LearnerParams::Subgradient(SubgradientOptions {
            lambda: Some(main.model.lambda),
            ..Default::default()
        }),
        select: None,
        loss_scale: Some(main.model.loss.scale),
        ..main_config.clone()
    };
    Ok(train(train_data, &config, observer)?)
}

/// Step 8: `metrics.json`, `report.md` and `index.html`.
fn write_report(
    out: &Path,
    metrics: &DemoMetrics,
    written: &mut Vec<PathBuf>,
) -> Result<(), DemoError> {
    let mp = out.join("metrics.json");
    crate::io::write_json(&mp, metrics)?;
    written.push(mp);
    let report = report::report_md(metrics);
    let rp = out.join("report.md");
    crate::io::write_atomic(&rp, report.as_bytes())?;
    written.push(rp);
    let hp = out.join("index.html");
    crate::io::write_atomic(&hp, report::report_html(&report).as_bytes())?;
    written.push(hp);
    Ok(())
}

/// Runs the demo into `out` (created), reporting progress lines to `progress`; `observer`
/// sees every training iteration (and may stop training).
pub fn run_demo(
    config: &DemoConfig,
    out: &Path,
    observer: &mut dyn Observer,
    progress: &mut dyn FnMut(&str),
) -> Result<DemoOutcome, DemoError> {
    let t0 = Instant::now();
    let mut say = |s: &str| progress(&format!("[{:5.1} s] {s}", t0.elapsed().as_secs_f64()));
    let data = generate_data(config, out)?;
    say(&format!(
        "generated {} and {}",
        data.manifests[0].display(),
        data.manifests[1].display()
    ));
    let mut written: Vec<PathBuf> = Vec::new();

    // nonnegative weights: the generator's costs only rise with the features, and the
    // demo compares the bundle method with the subgradient method on the paper's box
    let main_config = TrainConfig {
        select: Some(SelectConfig::default()),
        signed_weights: Some(false),
        ..Default::default()
    };
    // the training data as the pipeline takes it, once for both runs
    let train_data = Dataset::Grid(data.train.clone());
    let (trained, heldout_history) = train_main(&data, &train_data, &main_config, observer)?;
    let model_path = out.join("model.json");
    trained.model.write(&model_path)?;
    written.push(model_path);
    say(&format!(
        "trained in {:.1} s ({} iterations)",
        trained.seconds, trained.model.iterations
    ));
    let theta = trained.model.theta();

    let (heldout_paths, heldout, train_summary) = evaluate_main(&data, &theta)?;
    say(&format!(
        "held-out mean cost ratio {:.4}",
        heldout.mean_cost_ratio.unwrap_or(f64::NAN)
    ));

    let lambda = main_config.lambda_value();
    let learning_curve = more_demonstrations(&data, lambda, &trained, &heldout)?;
    say("learning curve done");

    // 5. pictures of the main experiment
    pictures::main_pictures(out, &data.train, &data.test, &theta, &mut written)?;
    say("pictures of the main experiment written");

    // 6. two behaviours from one map: roads vs trees, one demonstration each
    let behaviours =
        pictures::behaviour_pictures(out, config, &data.train.feature_names, lambda, &mut written)?;
    say("two behaviours done");

    let sg = subgradient_comparison(&train_data, &main_config, &trained, observer)?;
    say(&format!(
        "subgradient comparison: objective {:.4} after {} iterations ({:.1} s)",
        sg.model.objective, sg.model.iterations, sg.seconds
    ));
    pictures::png(
        out,
        "convergence.png",
        &pictures::convergence_chart(&trained, &sg)?,
        &mut written,
    )?;

    let metrics = DemoMetrics {
        dataset: DatasetMetrics {
            map_size: config.size,
            train_maps: data.train.maps.len(),
            train_paths: data.train.maps.iter().map(|m| m.paths.len()).sum(),
            test_maps: data.test.maps.len(),
            test_paths: heldout.paths,
            expert: Behaviour::Roads.name(),
            features: data.train.feature_names.clone(),
        },
        training: TrainingMetrics {
            algorithm: trained.model.algorithm.name(),
            lambda: trained.model.lambda,
            main: LearnerMetrics::of(&trained),
            subgradient: LearnerMetrics::of(&sg),
        },
        train: train_summary,
        heldout: heldout.clone(),
        heldout_paths,
        learning_curve,
        behaviours,
        heldout_history,
        seconds: t0.elapsed().as_secs_f64(),
    };
    write_report(out, &metrics, &mut written)?;
    Ok(DemoOutcome {
        heldout,
        files: written,
        data: data.folder,
        seconds: t0.elapsed().as_secs_f64(),
    })
}
