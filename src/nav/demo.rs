//! The paper's 2-D navigation experiment end to end (what `mmp demo` runs): generate terrain
//! and a road-loving expert's paths, train with `mmp train --select`'s defaults, evaluate on
//! held-out maps, learn two behaviours from one map, compare the bundle learner with the
//! subgradient method, and write pictures, `metrics.json`, `report.md`, `index.html`, the
//! model and the datasets into one folder.

use super::experiments::{learning_curve, two_behaviours, CurvePoint, ExperimentError};
use super::{evaluate, feature_image, generate_split, summarise, Behaviour, EvalSummary};
use super::{GenerateError, NavSynth};
use crate::data::GridDataset;
use crate::io::IoError;
use crate::learn::{Control, IterationRecord, Observer};
use crate::learn::{GridExample, GridLoss, GridMap};
use crate::plan::{GridSearch, PlanError};
use crate::render::figure::{
    cost_panel, value_panel, Figure, Key, LegendPosition, LineChart, Panel, RenderError, Series,
    TickLabels,
};
use crate::render::{cell_scale, draw_path, Canvas, AUGMENTED, EXPERT, PLANNED};
use crate::train::{
    train, Dataset, LearnerParams, SelectConfig, SubgradientOptions, TrainConfig, TrainError,
    Trained,
};
use serde_json::json;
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
    history: Vec<(usize, f64, f64)>,
}

impl Observer for HeldOutTracker<'_> {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        if r.iteration == 1 || r.iteration % self.every == 0 {
            if let Ok(e) = evaluate(self.test, r.weights) {
                let s = summarise(&e);
                self.history.push((
                    r.iteration,
                    s.mean_loss,
                    s.mean_cost_ratio.unwrap_or(f64::NAN),
                ));
            }
        }
        self.inner.observe(r)
    }
    fn poll(&mut self) -> Control {
        self.inner.poll()
    }
}

/// The terrain classes of [`feature_image`] as legend keys.
pub fn terrain_keys() -> Vec<Key> {
    vec![
        Key::Swatch([105, 95, 90], "road".into()),
        Key::Swatch([30, 100, 40], "trees".into()),
        Key::Swatch([60, 110, 200], "water".into()),
        Key::Swatch([140, 190, 100], "grass".into()),
        Key::Swatch([30, 30, 30], "blocked (building)".into()),
    ]
}

/// The note under every terrain picture.
const TERRAIN_NOTE: &str =
    "Terrain colours show each cell's class; darker shades of a class are steeper (slope feature).";
/// The note under every cost picture.
const COST_NOTE: &str = "Learned costs are relative (a cost function is only defined up to a \
    factor); the colour scale is logarithmic between the 2nd and 98th percentile of the cells, \
    blocked cells black.";

fn terrain_panel(title: &str, image: Canvas) -> Panel {
    Panel {
        title: title.into(),
        image,
        colour_bar: None,
    }
}

/// Each feature layer of `map` as its own panel, on one shared scale from 0 to the largest
/// feature value.
pub fn features_figure(map: &GridMap, names: &[String], scale: usize) -> Figure {
    let high = map.features().iter().fold(0.0f64, |m, &v| m.max(v as f64));
    let panels = (0..map.dim())
        .map(|j| {
            let values: Vec<f64> = (0..map.cells())
                .map(|x| {
                    if map.is_blocked(x) {
                        f64::NAN
                    } else {
                        map.cell(x)[j] as f64
                    }
                })
                .collect();
            let name = names.get(j).map_or(format!("feature {j}"), |n| n.clone());
            value_panel(
                &name,
                map.rows(),
                map.cols(),
                &values,
                scale,
                high,
                "feature value",
            )
        })
        .collect();
    Figure {
        title: format!("the {} terrain features of the first training map", map.dim()),
        panels,
        columns: 4,
        legend: vec![],
        notes: vec![format!(
            "Every panel uses the same scale (0 to {high:.2}); blocked cells (buildings) are black. \
             The learner sees only these layers, never the terrain class names."
        )],
    }
}

fn png(out: &Path, name: &str, img: &Canvas, written: &mut Vec<PathBuf>) -> Result<(), IoError> {
    let p = out.join(name);
    crate::io::png::write_png(&p, img)?;
    written.push(p);
    Ok(())
}

fn path_keys(planned: bool) -> Vec<Key> {
    let mut k = vec![Key::Line(EXPERT, "expert's path".into())];
    if planned {
        k.push(Key::Line(PLANNED, "planned with the learned cost".into()));
    }
    k.push(Key::Start);
    k.push(Key::Goal);
    k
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
    let synth = NavSynth {
        size: config.size,
        maps: 2,
        paths: 4,
        seed: config.seed,
        behaviour: Behaviour::Roads,
        noise: 0.0,
    };
    // 1. data: a road-loving expert, 2 training maps × 4 paths, 4 held-out maps × 4 paths,
    // generated in memory (refused before anything is created when it cannot fit)
    let (train_ds, test) = generate_split(&synth, 4)?;
    let data_dir = out.join("data");
    let mut manifests = Vec::new();
    for (name, ds) in [("train", &train_ds), ("test", &test)] {
        let dir = data_dir.join(name);
        std::fs::create_dir_all(&dir).map_err(|source| DemoError::Create {
            path: dir.clone(),
            source,
        })?;
        let m = dir.join("manifest.json");
        crate::io::grid::write_grid(&m, ds)?;
        manifests.push(m);
    }
    let mut say = |s: &str| progress(&format!("[{:5.1} s] {s}", t0.elapsed().as_secs_f64()));
    say(&format!(
        "generated {} and {}",
        manifests[0].display(),
        manifests[1].display()
    ));
    let mut written: Vec<PathBuf> = Vec::new();

    // 2. train with mmp train --select's defaults, tracking held-out quality along the way
    let train_config = TrainConfig {
        select: Some(SelectConfig::default()),
        ..Default::default()
    };
    let data = Dataset::Grid(train_ds.clone());
    let mut tracker = HeldOutTracker {
        inner: observer,
        test: &test,
        every: (train_config.learner.iterations() / 50).max(1),
        history: Vec::new(),
    };
    let trained = train(&data, &train_config, &mut tracker)?;
    let heldout_history = std::mem::take(&mut tracker.history);
    let observer = tracker.inner;
    let model_path = out.join("model.json");
    trained.model.write(&model_path)?;
    written.push(model_path);
    say(&format!(
        "trained in {:.1} s ({} iterations)",
        trained.seconds, trained.model.iterations
    ));
    let theta = trained.model.theta();

    // 3. held-out evaluation
    let eval_err = |e: crate::eval::EvalError| DemoError::Example(e.to_string());
    let evals = evaluate(&test, &theta).map_err(eval_err)?;
    let summary = summarise(&evals);
    let train_summary = summarise(&evaluate(&train_ds, &theta).map_err(eval_err)?);
    say(&format!(
        "held-out mean cost ratio {:.4}",
        summary.mean_cost_ratio.unwrap_or(f64::NAN)
    ));

    // 4. more demonstrations: 1, 2, 4, 8 training paths (the 8-path point is the main model)
    let mut curve = learning_curve(&train_ds, &test, &[1, 2, 4], train_config.lambda_value())?;
    curve.push(CurvePoint {
        demonstrations: train_ds.maps.iter().map(|m| m.paths.len()).sum(),
        lambda: trained.model.lambda,
        mean_cost_ratio: summary.mean_cost_ratio,
        mean_loss: summary.mean_loss,
    });
    say("learning curve done");

    // 5. pictures of the main experiment
    main_pictures(out, &train_ds, &test, &theta, &mut written)?;
    say("pictures of the main experiment written");

    // 6. two behaviours from one map: roads vs trees, one demonstration each
    let behaviours = behaviour_pictures(
        out,
        config,
        &train_ds.feature_names,
        train_config.lambda_value(),
        &mut written,
    )?;
    say("two behaviours done");

    // 7. convergence: the bundle learner against the paper's subgradient method
    let sg_config = TrainConfig {
        learner: LearnerParams::Subgradient(SubgradientOptions {
            lambda: Some(trained.model.lambda),
            ..Default::default()
        }),
        select: None,
        loss_scale: Some(trained.model.loss.scale),
        ..train_config.clone()
    };
    let sg = train(&data, &sg_config, observer)?;
    say(&format!(
        "subgradient comparison: objective {:.4} after {} iterations ({:.1} s)",
        sg.model.objective, sg.model.iterations, sg.seconds
    ));
    png(
        out,
        "convergence.png",
        &convergence_chart(&trained, &sg)?,
        &mut written,
    )?;

    // 8. metrics and report
    let names = &train_ds.feature_names;
    let metrics = json!({
        "dataset": {
            "map_size": config.size,
            "train_maps": train_ds.maps.len(),
            "train_paths": train_ds.maps.iter().map(|m| m.paths.len()).sum::<usize>(),
            "test_maps": test.maps.len(),
            "test_paths": summary.paths,
            "expert": "roads",
            "features": names,
        },
        "training": {
            "algorithm": trained.model.algorithm.name(),
            "lambda": trained.model.lambda,
            "iterations": trained.model.iterations,
            "objective": trained.model.objective,
            "certified_gap": trained.model.training.gap,
            "oracle_calls": trained.model.training.oracle_calls,
            "seconds": trained.seconds,
            "subgradient": {
                "objective": sg.model.objective,
                "iterations": sg.model.iterations,
                "certified_gap": sg.model.training.gap,
                "oracle_calls": sg.model.training.oracle_calls,
                "seconds": sg.seconds,
            },
        },
        "train": summary_json(&train_summary),
        "heldout": summary_json(&summary),
        "heldout_paths": evals,
        "learning_curve": curve,
        "behaviours": behaviours,
        "heldout_history": heldout_history.iter().map(|h| json!({"iteration": h.0, "mean_loss": h.1, "mean_cost_ratio": h.2})).collect::<Vec<_>>(),
        "seconds": t0.elapsed().as_secs_f64(),
    });
    let mp = out.join("metrics.json");
    crate::io::write_json(&mp, &metrics)?;
    written.push(mp);
    let report = super::report::report_md(&metrics);
    let rp = out.join("report.md");
    crate::io::write_atomic(&rp, report.as_bytes())?;
    written.push(rp);
    let hp = out.join("index.html");
    crate::io::write_atomic(&hp, super::report::report_html(&report).as_bytes())?;
    written.push(hp);
    Ok(DemoOutcome {
        heldout: summary,
        files: written,
        data: data_dir,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

fn summary_json(s: &EvalSummary) -> serde_json::Value {
    json!({"paths": s.paths, "mean_cost_ratio": s.mean_cost_ratio, "mean_loss": s.mean_loss, "mean_overlap": s.mean_overlap})
}

/// features, expert_demo, learned_cost, loss_augmented and triptych.
fn main_pictures(
    out: &Path,
    train_ds: &GridDataset,
    test: &GridDataset,
    theta: &[f64],
    written: &mut Vec<PathBuf>,
) -> Result<(), DemoError> {
    let rec = &train_ds.maps[0];
    let map = &rec.map;
    let names = &train_ds.feature_names;
    let s = cell_scale(map.rows().max(map.cols()), 512);
    let lw = (s as f64 * 0.55).max(2.0);
    let fs = cell_scale(map.rows().max(map.cols()), 256);
    png(
        out,
        "features.png",
        &features_figure(map, names, fs).render()?,
        written,
    )?;

    let terrain = feature_image(map, names, s);
    let mut demo_img = terrain.clone();
    for p in &rec.paths {
        draw_path(&mut demo_img, p, s, EXPERT, lw);
    }
    let mut legend = path_keys(false);
    legend.extend(terrain_keys());
    let demo_fig = Figure {
        title: format!(
            "the expert's {} demonstrations on the first training map",
            rec.paths.len()
        ),
        panels: vec![terrain_panel("terrain and expert paths", demo_img.clone())],
        columns: 1,
        legend,
        notes: vec![TERRAIN_NOTE.into()],
    };
    png(out, "expert_demo.png", &demo_fig.render()?, written)?;

    let learned_cost = map.cost_map(theta);
    let mut cost = cost_panel(
        "learned cost and the expert's paths",
        map.rows(),
        map.cols(),
        &learned_cost,
        s,
    );
    for p in &rec.paths {
        draw_path(&mut cost.image, p, s, EXPERT, lw);
    }
    let cost_fig = Figure {
        title: "the learned cost of the first training map".into(),
        panels: vec![cost.clone()],
        columns: 1,
        legend: path_keys(false),
        notes: vec![COST_NOTE.into()],
    };
    png(out, "learned_cost.png", &cost_fig.render()?, written)?;

    // the loss-augmented plan underneath, wide, and the expert's path on top, narrow, so
    // that both show where they coincide
    let expert_path = &rec.paths[0];
    let ex0 = GridExample::new(
        map.clone(),
        expert_path.clone(),
        train_ds.planner(0),
        GridLoss::State,
        1.0,
        1.0,
    )
    .map_err(|e| DemoError::Example(format!("maps[0].paths[0]: {e}")))?;
    let aug = ex0
        .plan_path(theta, true)
        .map_err(|e| DemoError::Example(format!("maps[0].paths[0]: {e}")))?;
    let mut aug_panel = cost_panel(
        "loss-augmented plan at the learned weights",
        map.rows(),
        map.cols(),
        &learned_cost,
        s,
    );
    draw_path(&mut aug_panel.image, &aug, s, AUGMENTED, lw * 2.2);
    draw_path(&mut aug_panel.image, expert_path, s, EXPERT, lw * 0.8);
    let aug_fig = Figure {
        title: "what the margin pushes against".into(),
        panels: vec![aug_panel],
        columns: 1,
        legend: vec![
            Key::Line(EXPERT, "expert's path".into()),
            Key::Line(AUGMENTED, "loss-augmented plan (wide, underneath)".into()),
            Key::Start,
            Key::Goal,
        ],
        notes: vec![
            "The loss-augmented plan is the cheapest path once every cell off the expert's path \
             is made cheaper by the loss; training raises its cost above the expert's by the margin."
                .into(),
            COST_NOTE.into(),
        ],
    };
    png(out, "loss_augmented.png", &aug_fig.render()?, written)?;

    // planning in a new environment
    let trec = &test.maps[0];
    let tmap = &trec.map;
    let tcost = tmap.cost_map(theta);
    let texp = &trec.paths[0];
    let tplan = test.planner(0).shortest_path(
        &tcost,
        texp[0],
        *texp.last().unwrap_or(&texp[0]),
        &mut GridSearch::default(),
    )?;
    let mut new_img = feature_image(tmap, names, s);
    draw_path(&mut new_img, texp, s, EXPERT, lw * 1.6);
    draw_path(&mut new_img, &tplan.cells, s, PLANNED, lw * 0.8);
    let mut legend = path_keys(true);
    legend.extend(terrain_keys());
    let trip = Figure {
        title: "learn from demonstrations, then plan in a map never seen".into(),
        panels: vec![
            terrain_panel("1. the expert's demonstrations", demo_img),
            Panel {
                title: "2. the learned cost".into(),
                ..cost
            },
            terrain_panel("3. planning on a held-out map", new_img),
        ],
        columns: 3,
        legend,
        notes: vec![TERRAIN_NOTE.into(), COST_NOTE.into()],
    };
    png(out, "triptych.png", &trip.render()?, written)?;
    Ok(())
}

/// behaviours.png and the behaviours' metrics.
fn behaviour_pictures(
    out: &Path,
    config: &DemoConfig,
    names: &[String],
    lambda: f64,
    written: &mut Vec<PathBuf>,
) -> Result<Vec<serde_json::Value>, DemoError> {
    let two = two_behaviours(config.size, config.seed, lambda)?;
    let (bmap, hmap) = (&two.train_map, &two.heldout_map);
    let s = cell_scale(bmap.rows().max(bmap.cols()), 384);
    let lw = (s as f64 * 0.55).max(2.0);
    let mut panels = Vec::new();
    let mut behaviours = Vec::new();
    for run in &two.runs {
        let w = &run.theta;
        let mut d = feature_image(bmap, names, s);
        draw_path(&mut d, &run.demonstration, s, EXPERT, lw * 1.3);
        let mut c = cost_panel(
            &format!("cost learned from the {} expert", run.behaviour.name()),
            bmap.rows(),
            bmap.cols(),
            &bmap.cost_map(w),
            s,
        );
        draw_path(&mut c.image, &run.demonstration, s, EXPERT, lw);
        let mut h = feature_image(hmap, names, s);
        draw_path(&mut h, &run.heldout_expert, s, EXPERT, lw * 1.6);
        draw_path(&mut h, &run.heldout_planned, s, PLANNED, lw * 0.8);
        panels.push(terrain_panel(
            &format!("{} expert: one demonstration", run.behaviour.name()),
            d,
        ));
        panels.push(c);
        panels.push(terrain_panel(
            &format!("new map: cost ratio {:.3}", run.heldout_cost_ratio),
            h,
        ));
        behaviours.push(json!({
            "expert": run.behaviour.name(),
            "learned_bias": w[0],
            "learned_weights": names.iter().zip(&w[1..]).map(|(n, v)| (n.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
            "heldout_cost_ratio": run.heldout_cost_ratio,
            "heldout_fraction_on_road": run.heldout_on_road,
            "heldout_fraction_in_trees": run.heldout_in_trees,
        }));
    }
    let mut legend = path_keys(true);
    legend.extend(terrain_keys());
    let fig = Figure {
        title: "two behaviours from one map: an expert who keeps to roads, one who hides in trees"
            .into(),
        panels,
        columns: 3,
        legend,
        notes: vec![
            "Each learned-cost panel has its own colour scale (its bar below it): the two costs \
             are learned separately and are each defined only up to a factor."
                .into(),
            TERRAIN_NOTE.into(),
        ],
    };
    png(out, "behaviours.png", &fig.render()?, written)?;
    Ok(behaviours)
}

const BUNDLE: [u8; 3] = crate::render::SERIES_COLOURS[0];
const SUBGRADIENT: [u8; 3] = crate::render::SERIES_COLOURS[2];

/// Best objective and certified lower bound of both learners against planning calls.
fn convergence_chart(bundle: &Trained, sg: &Trained) -> Result<Canvas, RenderError> {
    let curve = |t: &Trained, lower: bool| -> Vec<(f64, f64)> {
        t.history
            .iter()
            .map(|p| {
                // c ≥ 0, so max(L, 0) is a bound too
                let y = if lower {
                    p.lower_bound.max(0.0)
                } else {
                    p.best_objective
                };
                ((p.oracle_calls as f64).log10(), y)
            })
            .collect()
    };
    let (bu, bl, su, sl) = (
        curve(bundle, false),
        curve(bundle, true),
        curve(sg, false),
        curve(sg, true),
    );
    LineChart {
        title: "convergence: best objective found and certified lower bound",
        x_label: "loss-augmented planning calls (log scale)",
        y_label: "MMP objective c(w)",
        series: vec![
            Series::new("bundle: best objective", BUNDLE, &bu, false),
            Series::new("bundle: lower bound", BUNDLE, &bl, true),
            Series::new("subgradient: best objective", SUBGRADIENT, &su, false),
            Series::new("subgradient: lower bound", SUBGRADIENT, &sl, true),
        ],
        notes: vec![
            "The optimum lies between each learner's best objective (solid, an upper bound) and \
             its certified lower bound (dashed; drawn as max(L, 0), since the objective is never \
             negative). The subgradient method's best objective stays at its starting value for \
             most of its run: its step 1/(λt) is large at the selected λ, so its early iterates \
             overshoot and are all worse than the start; it improves only once the steps have \
             shrunk. The bundle method needs no step size."
                .into(),
        ],
        width: 960,
        height: 540,
        legend_at: LegendPosition::MiddleRight,
        x_ticks: TickLabels::PowersOfTen,
    }
    .render()
}
