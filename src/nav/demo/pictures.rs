//! The demo's pictures: the terrain features, the main experiment (demonstrations, learned
//! cost, loss-augmented plan, held-out triptych), the two behaviours and convergence.

use super::metrics::BehaviourMetrics;
use super::{DemoConfig, DemoError};
use crate::data::GridDataset;
use crate::io::IoError;
use crate::learn::{GridExample, GridLoss, GridMap};
use crate::nav::experiments::two_behaviours;
use crate::nav::feature_image;
use crate::plan::GridSearch;
use crate::render::figure::{
    cost_panel, value_panel, Figure, Key, LegendPosition, LineChart, Panel, RenderError, Series,
    TickLabels,
};
use crate::render::{cell_scale, draw_path, Canvas, AUGMENTED, EXPERT, PLANNED};
use crate::train::Trained;
use std::path::{Path, PathBuf};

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

pub(super) fn terrain_panel(title: &str, image: Canvas) -> Panel {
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

pub(super) fn png(
    out: &Path,
    name: &str,
    img: &Canvas,
    written: &mut Vec<PathBuf>,
) -> Result<(), IoError> {
    let p = out.join(name);
    crate::io::png::write_png(&p, img)?;
    written.push(p);
    Ok(())
}

pub(super) fn path_keys(planned: bool) -> Vec<Key> {
    let mut k = vec![Key::Line(EXPERT, "expert's path".into())];
    if planned {
        k.push(Key::Line(PLANNED, "planned with the learned cost".into()));
    }
    k.push(Key::Start);
    k.push(Key::Goal);
    k
}

/// features, expert_demo, learned_cost, loss_augmented and triptych.
pub(super) fn main_pictures(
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
pub(super) fn behaviour_pictures(
    out: &Path,
    config: &DemoConfig,
    names: &[String],
    lambda: f64,
    written: &mut Vec<PathBuf>,
) -> Result<Vec<BehaviourMetrics>, DemoError> {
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
        behaviours.push(BehaviourMetrics {
            expert: run.behaviour.name(),
            learned_bias: w[0],
            learned_weights: names.iter().cloned().zip(w[1..].iter().copied()).collect(),
            heldout_cost_ratio: run.heldout_cost_ratio,
            heldout_fraction_on_road: run.heldout_on_road,
            heldout_fraction_in_trees: run.heldout_in_trees,
        });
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
pub(super) fn convergence_chart(bundle: &Trained, sg: &Trained) -> Result<Canvas, RenderError> {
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
