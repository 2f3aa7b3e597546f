//! The demo's report: Markdown from its metrics, and the same as a standalone HTML page.

use super::metrics::DemoMetrics;

/// A number with 4 decimals, `-` when there is none.
fn f(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or("-".into(), |x| format!("{x:.4}"))
}

/// A count, `-` when there is none.
fn n(v: Option<u64>) -> String {
    v.map_or("-".into(), |x| x.to_string())
}

/// The demo's report in Markdown, from its metrics.
pub fn report_md(m: &DemoMetrics) -> String {
    let d = &m.dataset;
    let t = &m.training;
    let mut s = String::new();
    s.push_str("# mmp demo: learning a cost map from demonstrations\n\n");
    let gap = format!("{:.1e}", t.main.certified_gap.unwrap_or(f64::NAN));
    s.push_str(&format!(
        "An expert who keeps to roads drove {} paths on {} generated {}×{} maps. Maximum Margin \
         Planning (the bundle learner of `mmp train --select`: λ = {} chosen by cross-validation, \
         {} iterations, certified gap {}, {:.1} s) learned a linear cost over {} terrain \
         features; the learned planner was then run on {} paths of {} held-out maps.\n\n\
         Files: [report.md](report.md), [metrics.json](metrics.json), [model.json](model.json) \
         (the learned model), and the datasets in `data/`.\n\n",
        d.train_paths,
        d.train_maps,
        d.map_size,
        d.map_size,
        t.lambda,
        t.main.iterations,
        gap,
        t.main.seconds,
        d.features.len(),
        d.test_paths,
        d.test_maps
    ));
    s.push_str("| set | mean cost ratio | mean loss | mean overlap |\n|---|---|---|---|\n");
    for (name, e) in [("training", &m.train), ("held-out", &m.heldout)] {
        s.push_str(&format!(
            "| {name} | {} | {} | {} |\n",
            f(e.mean_cost_ratio),
            f(Some(e.mean_loss)),
            f(Some(e.mean_overlap))
        ));
    }
    s.push_str(
        "\nCost ratio = true cost of the planned path / true cost of the expert's path (1.0 is \
                as good as the expert); loss = fraction of the expert's cells the plan misses; \
                overlap = |plan ∩ expert| / |plan ∪ expert|.\n\n",
    );
    s.push_str(
        "![learn, then plan on a new map](triptych.png)\n\nThe expert's demonstrations, the \
         cost learned from them (its colour bar below it) and, on a held-out map, the expert's \
         path beside the one planned with the learned cost.\n\n",
    );
    s.push_str("## The training data and what was learned\n\n");
    s.push_str(
        "![expert demonstrations](expert_demo.png)\n\n![learned cost](learned_cost.png)\n\n\
         ![loss-augmented plan](loss_augmented.png)\n\n![the eight features](features.png)\n\n",
    );
    s.push_str("## Two behaviours from one map\n\nOne demonstration each, same start and goal: an expert who \
                keeps to roads and one who hides in the trees.\n\n![behaviours](behaviours.png)\n\n");
    s.push_str("| expert | held-out cost ratio | planned path on road | planned path in trees |\n|---|---|---|---|\n");
    for b in &m.behaviours {
        s.push_str(&format!(
            "| {} | {} | {:.0}% | {:.0}% |\n",
            b.expert,
            f(Some(b.heldout_cost_ratio)),
            100.0 * b.heldout_fraction_on_road,
            100.0 * b.heldout_fraction_in_trees
        ));
    }
    s.push_str("\n## More demonstrations\n\n| demonstrations | held-out mean cost ratio | held-out mean loss |\n|---|---|---|\n");
    for c in &m.learning_curve {
        s.push_str(&format!(
            "| {} | {} | {} |\n",
            c.demonstrations,
            f(c.mean_cost_ratio),
            f(Some(c.mean_loss))
        ));
    }
    s.push_str(&format!(
        "\n## Convergence\n\nThe default learner (bundle method) reached objective {} with a certified gap of {} after {} loss-augmented planning calls; the paper's subgradient method reached {} (certified gap {}) after {} calls. Each curve is the best objective found (an upper bound on the optimum) and the learner's certified lower bound; the optimum lies between them.\n\n![convergence](convergence.png)\n",
        f(Some(t.main.objective)),
        f(t.main.certified_gap),
        n(t.main.oracle_calls),
        f(Some(t.subgradient.objective)),
        f(t.subgradient.certified_gap),
        n(t.subgradient.oracle_calls),
    ));
    s
}

/// The report as a standalone HTML page (Markdown by pulldown-cmark, with tables).
pub fn report_html(md: &str) -> String {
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
