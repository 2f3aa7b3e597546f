//! `mmp demo [--out DIR]`: the paper's 2-D navigation experiment end to end, on built-in
//! defaults — generate terrain and expert paths, train with `mmp train`'s defaults, evaluate
//! on held-out maps, and write pictures, `metrics.json`, `report.md` and `index.html`.

use super::gen::write_split;
use super::train::{train_on, TrainArgs};
use anyhow::{Context, Result};
use clap::Parser;
use mmp::learn::{GridExample, GridLoss};
use mmp::nav::{evaluate, feature_image, summarise, Behaviour, NavSynth};
use mmp::plan::GridSearch;
use mmp::render::{
    cell_scale, cost_image, draw_path, legend, line_plot_shared, panels, stack, Canvas, Series,
    AUGMENTED, EXPERT, PLANNED,
};
use serde_json::json;
use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args, Debug, Clone)]
pub struct DemoArgs {
    /// Output folder (created if needed).
    #[arg(long, default_value = "mmp-demo")]
    pub out: PathBuf,
    /// Map side in cells.
    #[arg(long, default_value_t = 128)]
    pub size: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[derive(Parser)]
struct TrainCli {
    #[command(flatten)]
    args: TrainArgs,
}

/// `mmp train --select`'s defaults, exactly as the command line would set them.
fn default_train_args(dataset: &Path, output: &Path) -> TrainArgs {
    let mut a = TrainCli::parse_from([
        "train".as_ref(),
        dataset.as_os_str(),
        "--output".as_ref(),
        output.as_os_str(),
        "--select".as_ref(),
    ])
    .args;
    a.quiet = true;
    a
}

fn png(out: &Path, name: &str, img: &Canvas, written: &mut Vec<PathBuf>) -> Result<()> {
    let p = out.join(name);
    mmp::io::png::write_png(&p, img)?;
    written.push(p);
    Ok(())
}

pub fn run(a: &DemoArgs) -> Result<()> {
    let t0 = Instant::now();
    let out = &a.out;
    let synth = NavSynth {
        size: a.size,
        maps: 2,
        paths: 4,
        seed: a.seed,
        behaviour: Behaviour::Roads,
        noise: 0.0,
    };
    // 1. data: a road-loving expert, 2 training maps × 4 paths, 4 held-out maps × 4 paths,
    // generated in memory (refused before anything is created when it cannot fit), written
    // for the user, trained on in memory
    let (train_ds, test) = mmp::nav::generate_split(&synth, 4)?;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let mut written: Vec<PathBuf> = Vec::new();
    let say = |s: &str| eprintln!("[{:5.1} s] {s}", t0.elapsed().as_secs_f64());
    let (train_manifest, test_manifest) = write_split(&out.join("data"), &train_ds, &test)?;
    say(&format!(
        "generated {} and {}",
        train_manifest.display(),
        test_manifest.display()
    ));

    // 2. train with mmp train's defaults, tracking held-out loss along the way
    let model_path = out.join("model.json");
    let targs = default_train_args(&train_manifest, &model_path);
    let heldout = RefCell::new(Vec::<(f64, f64, f64)>::new());
    let every = (targs.iterations / 50).max(1);
    let mut hook = |it: usize, w: &[f64]| {
        if it == 1 || it % every == 0 {
            if let Ok(e) = evaluate(&test, w) {
                let s = summarise(&e);
                heldout.borrow_mut().push((
                    it as f64,
                    s.mean_loss,
                    s.mean_cost_ratio.unwrap_or(f64::NAN),
                ));
            }
        }
    };
    let data = mmp::train::Dataset::Grid(train_ds.clone());
    let config = targs.config()?;
    let trained = train_on(&targs, &config, &data, Some(&mut hook))?;
    trained.model.write(&model_path)?;
    written.push(model_path.clone());
    say(&format!(
        "trained in {:.1} s ({} iterations)",
        trained.seconds, trained.model.iterations
    ));
    let theta = trained.model.theta();

    // 3. held-out evaluation
    let evals = evaluate(&test, &theta)
        .map_err(|(k, p, e)| anyhow::anyhow!("maps[{k}].paths[{p}]: {e}"))?;
    let summary = summarise(&evals);
    let train_summary = summarise(
        &evaluate(&train_ds, &theta)
            .map_err(|(k, p, e)| anyhow::anyhow!("maps[{k}].paths[{p}]: {e}"))?,
    );
    say(&format!(
        "held-out mean cost ratio {:.4}",
        summary.mean_cost_ratio.unwrap_or(f64::NAN)
    ));

    // 4. more demonstrations: 1, 2, 4, 8 training paths (the 8-path point is the main model)
    let mut curve =
        mmp::nav::experiments::learning_curve(&train_ds, &test, &[1, 2, 4], targs.lambda)?;
    curve.push(mmp::nav::experiments::CurvePoint {
        demonstrations: train_ds.maps.iter().map(|m| m.paths.len()).sum(),
        lambda: trained.model.lambda,
        mean_cost_ratio: summary.mean_cost_ratio,
        mean_loss: summary.mean_loss,
    });
    let curve: Vec<serde_json::Value> = curve.iter().map(|c| json!(c)).collect();
    say("learning curve done");

    // 5. pictures of the main experiment
    let rec = &train_ds.maps[0];
    let map = &rec.map;
    let s = cell_scale(map.rows().max(map.cols()), 512);
    let lw = (s as f64 * 0.55).max(2.0);
    let names = &train_ds.feature_names;
    let features = feature_image(map, names, s);
    let leg = legend(
        &[
            ([105, 95, 90], "road"),
            ([30, 100, 40], "trees"),
            ([60, 110, 200], "water"),
            ([140, 190, 100], "grass"),
            ([30, 30, 30], "building"),
        ],
        features.width.max(560),
    );
    png(
        out,
        "features.png",
        &stack(&[&features, &leg]),
        &mut written,
    )?;
    let expert_path = &rec.paths[0];
    let mut demo_img = features.clone();
    draw_path(&mut demo_img, expert_path, s, EXPERT, lw);
    png(out, "expert_demo.png", &demo_img, &mut written)?;
    let learned_cost = map.cost_map(&theta);
    let mut cost_img = cost_image(map.rows(), map.cols(), &learned_cost, s);
    draw_path(&mut cost_img, expert_path, s, EXPERT, lw);
    png(out, "learned_cost.png", &cost_img, &mut written)?;
    let planner = train_ds.planner(0);
    let ex0 = GridExample::new(
        map.clone(),
        expert_path.clone(),
        planner,
        GridLoss::State,
        1.0,
        1.0,
    )
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    let aug = ex0.plan_path(&theta, true)?;
    let mut aug_img = cost_image(map.rows(), map.cols(), &learned_cost, s);
    draw_path(&mut aug_img, expert_path, s, EXPERT, lw);
    draw_path(&mut aug_img, &aug, s, AUGMENTED, lw);
    let aug_leg = legend(
        &[(EXPERT, "expert"), (AUGMENTED, "loss-augmented plan")],
        aug_img.width,
    );
    png(
        out,
        "loss_augmented.png",
        &stack(&[&aug_img, &aug_leg]),
        &mut written,
    )?;
    // planning in a new environment
    let trec = &test.maps[0];
    let tmap = &trec.map;
    let tcost = tmap.cost_map(&theta);
    let tplanner = test.planner(0);
    let mut ws = GridSearch::default();
    let texp = &trec.paths[0];
    let tplan = tplanner.shortest_path(&tcost, texp[0], *texp.last().unwrap(), &mut ws)?;
    let mut new_img = feature_image(tmap, names, s);
    draw_path(&mut new_img, texp, s, EXPERT, lw * 1.6);
    draw_path(&mut new_img, &tplan.cells, s, PLANNED, lw * 0.8);
    let trip = panels(&[
        ("expert's demonstration", &demo_img),
        ("learned cost", &cost_img),
        ("planning in a new map", &new_img),
    ]);
    let trip_leg = legend(
        &[
            (EXPERT, "expert"),
            (PLANNED, "planned with the learned cost"),
        ],
        trip.width,
    );
    png(
        out,
        "triptych.png",
        &stack(&[&trip, &trip_leg]),
        &mut written,
    )?;
    say("pictures of the main experiment written");

    // 6. two behaviours from one map: roads vs trees, one demonstration each
    let two = mmp::nav::experiments::two_behaviours(a.size, a.seed, targs.lambda)?;
    let (bmap, hmap) = (&two.train_map, &two.heldout_map);
    let mut rows_img = Vec::new();
    let mut behaviours = Vec::new();
    for run in &two.runs {
        let w = &run.theta;
        let learned = bmap.cost_map(w);
        let mut d = feature_image(bmap, names, s);
        draw_path(&mut d, &run.demonstration, s, EXPERT, lw * 1.3);
        let mut c = cost_image(bmap.rows(), bmap.cols(), &learned, s);
        draw_path(&mut c, &run.demonstration, s, EXPERT, lw);
        let mut h = feature_image(hmap, names, s);
        draw_path(&mut h, &run.heldout_expert, s, EXPERT, lw * 1.6);
        draw_path(&mut h, &run.heldout_planned, s, PLANNED, lw * 0.8);
        let t1 = format!("{} expert: demonstration", run.behaviour.name());
        let t3 = format!("new map: cost ratio {:.3}", run.heldout_cost_ratio);
        rows_img.push(panels(&[
            (t1.as_str(), &d),
            ("learned cost", &c),
            (t3.as_str(), &h),
        ]));
        behaviours.push(json!({
            "expert": run.behaviour.name(),
            "learned_bias": w[0],
            "learned_weights": names.iter().zip(&w[1..]).map(|(n, v)| (n.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
            "heldout_cost_ratio": run.heldout_cost_ratio,
            "heldout_fraction_on_road": run.heldout_on_road,
            "heldout_fraction_in_trees": run.heldout_in_trees,
        }));
    }
    let refs: Vec<&Canvas> = rows_img.iter().collect();
    let beh_leg = legend(
        &[
            (EXPERT, "expert"),
            (PLANNED, "planned with the learned cost"),
        ],
        rows_img[0].width,
    );
    let mut all = refs.clone();
    all.push(&beh_leg);
    png(out, "behaviours.png", &stack(&all), &mut written)?;
    say("two behaviours done");

    // 7. convergence: the default (bundle) learner against the paper's subgradient method,
    // best objective (upper bound) and certified lower bound per loss-augmented planning call
    let sg_args = TrainArgs {
        algo: "subgradient".into(),
        select: false,
        lambda: trained.model.lambda,
        loss_scale: Some(trained.model.loss.scale),
        ..targs.clone()
    };
    let sg = train_on(&sg_args, &sg_args.config()?, &data, None)?;
    say(&format!(
        "subgradient comparison: objective {:.4} after {} iterations ({:.1} s)",
        sg.model.objective, sg.model.iterations, sg.seconds
    ));
    let curve_of = |h: &[mmp::train::HistoryPoint], lower: bool| -> Vec<(f64, f64)> {
        h.iter()
            .map(|p| {
                let y = if lower {
                    // c ≥ 0, so max(L, 0) is a bound too
                    p.lower_bound.max(0.0)
                } else {
                    p.best_objective
                };
                ((p.oracle_calls as f64).log10(), y)
            })
            .collect()
    };
    let (bu, bl) = (
        curve_of(&trained.history, false),
        curve_of(&trained.history, true),
    );
    let (su, sl) = (curve_of(&sg.history, false), curve_of(&sg.history, true));
    let plot = line_plot_shared(
        "convergence: best objective and certified lower bound",
        "log10 loss-augmented planning calls",
        &[
            Series {
                label: "bundle",
                color: [30, 90, 200],
                points: &bu,
            },
            Series {
                label: "bundle bound",
                color: [120, 170, 240],
                points: &bl,
            },
            Series {
                label: "subgradient",
                color: [220, 60, 40],
                points: &su,
            },
            Series {
                label: "subgr. bound",
                color: [240, 150, 120],
                points: &sl,
            },
        ],
    );
    png(out, "convergence.png", &plot, &mut written)?;

    // 8. metrics and report
    let ho = heldout.borrow();
    let metrics = json!({
        "dataset": {
            "map_size": a.size,
            "train_maps": train_ds.maps.len(),
            "train_paths": train_ds.maps.iter().map(|m| m.paths.len()).sum::<usize>(),
            "test_maps": test.maps.len(),
            "test_paths": summary.paths,
            "expert": "roads",
            "features": names,
        },
        "training": {
            "algorithm": trained.model.algorithm,
            "lambda": trained.model.lambda,
            "iterations": trained.model.iterations,
            "objective": trained.model.objective,
            "certified_gap": trained.model.training["gap"],
            "oracle_calls": trained.model.training["oracle_calls"],
            "seconds": trained.seconds,
            "subgradient": {
                "objective": sg.model.objective,
                "iterations": sg.model.iterations,
                "certified_gap": sg.model.training["gap"],
                "oracle_calls": sg.model.training["oracle_calls"],
                "seconds": sg.seconds,
            },
        },
        "train": summary_json(&train_summary),
        "heldout": summary_json(&summary),
        "heldout_paths": evals,
        "learning_curve": curve,
        "behaviours": behaviours,
        "heldout_history": ho.iter().map(|h| json!({"iteration": h.0, "mean_loss": h.1, "mean_cost_ratio": h.2})).collect::<Vec<_>>(),
        "seconds": t0.elapsed().as_secs_f64(),
    });
    let mp = out.join("metrics.json");
    mmp::io::write_json(&mp, &metrics)?;
    written.push(mp);
    let report = report_md(&metrics);
    let rp = out.join("report.md");
    mmp::io::write_atomic(&rp, report.as_bytes())?;
    written.push(rp);
    let hp = out.join("index.html");
    mmp::io::write_atomic(&hp, report_html(&report).as_bytes())?;
    written.push(hp);
    println!(
        "mmp demo: held-out mean cost ratio {:.4} over {} paths (1.0 = as good as the expert), mean loss {:.3}, overlap {:.3}; {:.1} s",
        summary.mean_cost_ratio.unwrap_or(f64::NAN),
        summary.paths,
        summary.mean_loss,
        summary.mean_overlap,
        t0.elapsed().as_secs_f64()
    );
    println!("wrote:");
    for w in &written {
        println!("  {}", w.display());
    }
    println!("  {} (datasets)", out.join("data").display());
    Ok(())
}

fn summary_json(s: &mmp::nav::EvalSummary) -> serde_json::Value {
    json!({"paths": s.paths, "mean_cost_ratio": s.mean_cost_ratio, "mean_loss": s.mean_loss, "mean_overlap": s.mean_overlap})
}

fn f(v: &serde_json::Value) -> String {
    v.as_f64().map_or("-".into(), |x| format!("{x:.4}"))
}

fn report_md(m: &serde_json::Value) -> String {
    let d = &m["dataset"];
    let mut s = String::new();
    s.push_str("# mmp demo: learning a cost map from demonstrations\n\n");
    let gap = format!(
        "{:.1e}",
        m["training"]["certified_gap"].as_f64().unwrap_or(f64::NAN)
    );
    s.push_str(&format!(
        "An expert who keeps to roads drove {} paths on {} generated {}×{} maps. Maximum Margin \
         Planning (the bundle learner of `mmp train --select`: λ = {} chosen by cross-validation, \
         {} iterations, certified gap {}, {:.1} s) learned a linear cost over {} terrain \
         features; the learned planner was then run on {} paths of {} held-out maps.\n\n\
         Files: [report.md](report.md), [metrics.json](metrics.json), [model.json](model.json) \
         (the learned model), and the datasets in `data/`.\n\n",
        d["train_paths"],
        d["train_maps"],
        d["map_size"],
        d["map_size"],
        m["training"]["lambda"],
        m["training"]["iterations"],
        gap,
        m["training"]["seconds"].as_f64().unwrap_or(0.0),
        d["features"].as_array().map_or(0, |a| a.len()),
        d["test_paths"],
        d["test_maps"]
    ));
    s.push_str("| set | mean cost ratio | mean loss | mean overlap |\n|---|---|---|---|\n");
    for (name, k) in [("training", "train"), ("held-out", "heldout")] {
        s.push_str(&format!(
            "| {name} | {} | {} | {} |\n",
            f(&m[k]["mean_cost_ratio"]),
            f(&m[k]["mean_loss"]),
            f(&m[k]["mean_overlap"])
        ));
    }
    s.push_str(
        "\nCost ratio = true cost of the planned path / true cost of the expert's path (1.0 is \
                as good as the expert); loss = fraction of the expert's cells the plan misses; \
                overlap = |plan ∩ expert| / |plan ∪ expert|.\n\n",
    );
    s.push_str("![triptych](triptych.png)\n\n*Left: the expert's demonstration (white) over the terrain \
                (road dark grey, trees dark green, water blue, grass light green, buildings black). Middle: the \
                learned cost (dark = cheap). Right: a held-out map, the expert's path (white) and the path \
                planned with the learned cost (magenta); green circle = start, red square = goal.*\n\n");
    s.push_str(
        "![expert demonstration](expert_demo.png)\n\n*The first training map with the \
                expert's paths (white; green circle = start, red square = goal).*\n\n",
    );
    s.push_str(
        "![learned cost](learned_cost.png)\n\n*The learned cost of the same map (dark = \
                cheap, bright = expensive; the scale is relative: costs are only defined up to a \
                factor), with the expert's paths.*\n\n",
    );
    s.push_str("![loss-augmented](loss_augmented.png)\n\n*The loss-augmented plan (orange) at the final \
                weights: the best path once every cell off the expert's path is made cheaper by the loss.*\n\n");
    s.push_str("## Two behaviours from one map\n\nOne demonstration each, same start and goal: an expert who \
                keeps to roads and one who hides in the trees.\n\n![behaviours](behaviours.png)\n\n");
    s.push_str("| expert | held-out cost ratio | planned path on road | planned path in trees |\n|---|---|---|---|\n");
    for b in m["behaviours"].as_array().into_iter().flatten() {
        s.push_str(&format!(
            "| {} | {} | {:.0}% | {:.0}% |\n",
            b["expert"].as_str().unwrap_or(""),
            f(&b["heldout_cost_ratio"]),
            100.0 * b["heldout_fraction_on_road"].as_f64().unwrap_or(0.0),
            100.0 * b["heldout_fraction_in_trees"].as_f64().unwrap_or(0.0)
        ));
    }
    s.push_str("\n## More demonstrations\n\n| demonstrations | held-out mean cost ratio | held-out mean loss |\n|---|---|---|\n");
    for c in m["learning_curve"].as_array().into_iter().flatten() {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            c["demonstrations"],
            f(&c["mean_cost_ratio"]),
            f(&c["mean_loss"])
        ));
    }
    let t = &m["training"];
    s.push_str(&format!(
        "\n## Convergence\n\nThe default learner (bundle method) reached objective {} with a certified gap of {} after {} loss-augmented planning calls; the paper's subgradient method reached {} (certified gap {}) after {} calls. Each curve is the best objective found (an upper bound on the optimum) and the learner's certified lower bound; the optimum lies between them.\n\n![convergence](convergence.png)\n\nFeatures alone: ![features](features.png)\n",
        f(&t["objective"]),
        f(&t["certified_gap"]),
        t["oracle_calls"],
        f(&t["subgradient"]["objective"]),
        f(&t["subgradient"]["certified_gap"]),
        t["subgradient"]["oracle_calls"],
    ));
    s
}

/// The report as a standalone HTML page (Markdown by pulldown-cmark, with tables).
fn report_html(md: &str) -> String {
    let parser = pulldown_cmark::Parser::new_ext(md, pulldown_cmark::Options::ENABLE_TABLES);
    let mut body = String::new();
    pulldown_cmark::html::push_html(&mut body, parser);
    format!(
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>mmp demo</title>\n\
         <style>body{{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;line-height:1.45}}\
         img{{max-width:100%}}table{{border-collapse:collapse;margin:1em 0}}\
         td,th{{border:1px solid #bbb;padding:4px 10px}}th{{background:#eee}}\
         code{{background:#f3f3f3;padding:0 3px}}</style></head><body>\n{body}</body></html>\n"
    )
}
