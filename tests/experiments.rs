//! The navigation experiments as library calls: the nearest free cell against brute force,
//! and the two behaviours learned from one demonstration each behave as their experts do.

use mmp::learn::GridMap;
use mmp::nav::experiments::{learning_curve, nearest_free_cell, two_behaviours};
use mmp::nav::{generate_dataset, Behaviour, NavSynth};
use mmp::rng::Rng;

#[test]
fn nearest_free_cell_is_the_closest_in_chebyshev_distance() {
    let mut rng = Rng(3);
    for _ in 0..20 {
        let (h, w) = (3 + rng.below(9), 3 + rng.below(9));
        let feats = vec![0.5f32; h * w];
        let blocked: Vec<bool> = (0..h * w).map(|_| rng.uniform() < 0.6).collect();
        let map = GridMap::new(h, w, 1, feats, Some(blocked.clone())).unwrap();
        let c = (rng.below(h), rng.below(w));
        let cheb = |a: (usize, usize)| {
            (a.0 as isize - c.0 as isize)
                .abs()
                .max((a.1 as isize - c.1 as isize).abs())
        };
        let best = (0..h * w)
            .filter(|&x| !blocked[x])
            .map(|x| cheb((x / w, x % w)))
            .min();
        match nearest_free_cell(&map, c) {
            Some(f) => {
                assert!(!blocked[f.0 * w + f.1]);
                assert_eq!(Some(cheb(f)), best);
            }
            None => assert_eq!(best, None),
        }
    }
}

#[test]
fn two_behaviours_follow_their_experts() {
    let two = two_behaviours(64, 2, 0.01).unwrap();
    assert_eq!(two.runs.len(), 2);
    let (roads, trees) = (&two.runs[0], &two.runs[1]);
    assert_eq!(roads.behaviour, Behaviour::Roads);
    assert!(roads.heldout_on_road > trees.heldout_on_road);
    assert!(trees.heldout_in_trees > roads.heldout_in_trees);
    for r in &two.runs {
        // each plans within 2% of its own expert on the held-out map (measured: 1.000, 1.005)
        assert!(
            r.heldout_cost_ratio >= 1.0 - 1e-9 && r.heldout_cost_ratio < 1.02,
            "{:?}: {}",
            r.behaviour,
            r.heldout_cost_ratio
        );
        assert_eq!(r.heldout_planned.first(), r.heldout_expert.first());
    }
}

#[test]
fn more_demonstrations_help() {
    let synth = NavSynth {
        size: 48,
        maps: 2,
        paths: 3,
        seed: 5,
        ..Default::default()
    };
    let train = generate_dataset(&synth).unwrap();
    let test = generate_dataset(&NavSynth { seed: 77, ..synth }).unwrap();
    let curve = learning_curve(&train, &test, &[1, 6], 0.01).unwrap();
    assert_eq!(curve[0].demonstrations, 1);
    assert_eq!(curve[0].lambda, 0.01);
    assert_eq!(curve[1].demonstrations, 6);
    let (one, all) = (
        curve[0].mean_cost_ratio.unwrap(),
        curve[1].mean_cost_ratio.unwrap(),
    );
    // measured: 1.737 from one demonstration, 1.010 from six
    assert!(one >= 1.0 - 1e-9 && all >= 1.0 - 1e-9);
    assert!(all < 1.03, "6 demos {all}");
    assert!(all < one - 0.3, "1 demo {one}, 6 demos {all}");
}

/// `nav::evaluate` on a 2×3 map worked by hand. Feature 1 marks cell (0,1); θ = (bias 1,
/// w 10) makes it cost 11, so the planner detours through row 1: (0,0) (1,0) (1,1) (1,2)
/// (0,2), 4 unit moves under the true cost 1 everywhere, against the expert's straight
/// (0,0) (0,1) (0,2) of 2 moves: cost ratio 4/2 = 2; the expert cells missed: (0,1), loss
/// 1/3; overlap |{(0,0),(0,2)}| / 6 cells = 1/3. With w = 0 the plan is the expert's.
#[test]
fn held_out_metrics_match_a_hand_computed_map() {
    use mmp::data::{GridDataset, GridRecord};
    use mmp::nav::{evaluate, summarise};
    use mmp::plan::Connectivity;
    use std::sync::Arc;
    let feats = vec![0f32, 1.0, 0.0, 0.0, 0.0, 0.0];
    let map = GridMap::new(2, 3, 1, feats, None).unwrap();
    let ds = GridDataset::new(
        vec!["marked".into()],
        Connectivity::Four,
        vec![GridRecord {
            map: Arc::new(map),
            paths: vec![vec![(0, 0), (0, 1), (0, 2)]],
            waypoints: vec![],
            weight: 1.0,
            true_cost: Some(vec![1.0; 6]),
        }],
    )
    .unwrap();
    let e = &evaluate(&ds, &[1.0, 10.0]).unwrap()[0];
    assert_eq!((e.planned_cells, e.expert_cells), (5, 3));
    assert!((e.cost_ratio.unwrap() - 2.0).abs() < 1e-12);
    assert!((e.loss - 1.0 / 3.0).abs() < 1e-12);
    assert!((e.overlap - 1.0 / 3.0).abs() < 1e-12);
    let same = &evaluate(&ds, &[1.0, 0.0]).unwrap()[0];
    assert_eq!(same.cost_ratio, Some(1.0));
    assert_eq!((same.loss, same.overlap), (0.0, 1.0));
    let s = summarise(&[e.clone(), same.clone()]);
    assert!((s.mean_cost_ratio.unwrap() - 1.5).abs() < 1e-12);
    assert!((s.mean_overlap - 2.0 / 3.0).abs() < 1e-12);
}
