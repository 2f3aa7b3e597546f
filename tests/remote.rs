//! Training with the planning done by shards (`mmp::train::remote`) equals training on one
//! machine bit for bit, for the bundle and the subgradient learner, grid and tabular data,
//! whatever the split; shards read from a manifest equal shards cut in memory; errors name
//! the map.

use mmp::data::{GraphDataset, GridDataset};
use mmp::learn::Silent;
use mmp::learn::{Augmented, PolicyGap};
use mmp::model::Model;
use mmp::nav::{generate_split, NavSynth};
use mmp::roads::RoadSynth;
use mmp::train::remote::{
    graph_part, tabular_part, train_remote, DatasetHeader, RemoteExamples, RemoteOracle, Shard,
};
use mmp::train::{read_dataset, train, Algorithm, Dataset, TrainConfig, TrainError};
use std::ops::Range;

/// Shards in this process, asked in order: the transport a cluster would provide.
struct InProcess(Vec<Shard>);

impl RemoteOracle for InProcess {
    fn plan(&self, w: &[f64]) -> Result<Vec<Augmented>, TrainError> {
        let mut out = Vec::new();
        for s in &self.0 {
            out.extend(s.plan(w)?);
        }
        Ok(out)
    }
    fn policy_gaps(&self, model: &Model) -> Result<Vec<PolicyGap>, TrainError> {
        let mut out = Vec::new();
        for s in &self.0 {
            out.extend(s.policy_gaps(model)?);
        }
        Ok(out)
    }
}

fn part(data: &Dataset, r: Range<usize>) -> Dataset {
    match data {
        Dataset::Grid(g) => Dataset::Grid(
            GridDataset::new_part(
                r.start,
                g.feature_names.clone(),
                g.connectivity,
                g.maps[r].to_vec(),
            )
            .unwrap(),
        ),
        Dataset::Tabular(t) => Dataset::Tabular(tabular_part(t.clone(), r).unwrap()),
        // a graph dataset's parts are its routes
        Dataset::Graph(g) => Dataset::Graph(graph_part(g.clone(), r).unwrap()),
    }
}

/// One road network of `mmp gen graph` with 7 routes.
fn one_road_network() -> Dataset {
    let s = RoadSynth {
        nodes: 150,
        routes: 7,
        test_routes: 1,
        seed: 4,
    };
    Dataset::Graph(s.generate().unwrap().0)
}

/// Three road networks of `mmp gen graph` in one graph dataset, 3–5 routes each.
fn roads() -> Dataset {
    let graphs = (0..3)
        .map(|k| {
            let s = RoadSynth {
                nodes: 100,
                routes: 3 + k,
                test_routes: 1,
                seed: 11 + k as u64,
            };
            s.generate().unwrap().0.graphs.remove(0)
        })
        .collect();
    let names = mmp::roads::ROAD_FEATURES
        .iter()
        .map(|s| s.to_string())
        .collect();
    Dataset::Graph(GraphDataset::new(names, graphs).unwrap())
}

fn shards_of(data: &Dataset, n: usize, config: &TrainConfig) -> (DatasetHeader, InProcess) {
    let header = DatasetHeader::of(data);
    let mut shards = Vec::new();
    let mut first = 0;
    for r in header.split(n) {
        let s = Shard::new(&part(data, r.clone()), r, first, config).unwrap();
        first += s.n_examples();
        shards.push(s);
    }
    (header, InProcess(shards))
}

fn constants(shards: &InProcess) -> RemoteExamples {
    RemoteExamples {
        weights: shards.0.iter().flat_map(|s| s.example_weights()).collect(),
        expert_counts: shards.0.iter().flat_map(|s| s.expert_counts()).collect(),
    }
}

/// `train_remote` on `n` in-process shards of `data` (built for `build`), trained with `config`.
fn remote(
    data: &Dataset,
    n: usize,
    build: &TrainConfig,
    config: &TrainConfig,
) -> Result<Model, TrainError> {
    let (header, shards) = shards_of(data, n, build);
    train_remote(
        &header,
        &constants(&shards),
        config,
        None,
        &shards,
        &mut Silent,
    )
    .map(|t| t.model)
}

fn nav() -> Dataset {
    let s = NavSynth {
        size: 24,
        maps: 3,
        paths: 2,
        seed: 5,
        ..Default::default()
    };
    Dataset::Grid(generate_split(&s, 1).unwrap().0)
}

fn assert_same(local: &Model, remote: &Model, what: &str) {
    let bits = |m: &Model| m.theta().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(local), bits(remote), "{what}: weights differ");
    assert_eq!(
        local.objective.to_bits(),
        remote.objective.to_bits(),
        "{what}: objectives {} vs {}",
        local.objective,
        remote.objective
    );
    assert_eq!(local.iterations, remote.iterations, "{what}");
    assert_eq!(local.loss, remote.loss, "{what}");
    assert_eq!(local.feature_names, remote.feature_names, "{what}");
    let (l, r) = (&local.training, &remote.training);
    assert_eq!(l.lower_bound, r.lower_bound, "{what}: lower_bound");
    assert_eq!(l.gap, r.gap, "{what}: gap");
    assert_eq!(l.oracle_calls, r.oracle_calls, "{what}: oracle_calls");
    assert_eq!(l.examples, r.examples, "{what}: examples");
    assert_eq!(
        l.expert_policy_gap, r.expert_policy_gap,
        "{what}: expert_policy_gap"
    );
}

#[test]
fn remote_training_equals_local_bit_for_bit() {
    let tabular = read_dataset("examples/tabular.json".as_ref()).unwrap();
    for (name, data) in [
        ("grid", nav()),
        ("tabular", tabular),
        ("graphs", roads()),
        ("one graph", one_road_network()),
    ] {
        for algorithm in [Algorithm::Bundle, Algorithm::Subgradient] {
            // a given λ: training whose planning runs elsewhere does not cross-validate
            let config = TrainConfig {
                learner: mmp::train::FlatOptions {
                    algorithm: Some(algorithm),
                    lambda: Some(0.01),
                    iterations: Some(40),
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..Default::default()
            };
            let local = train(&data, &config, &mut Silent).unwrap().model;
            // graph shards cut graphs between them: 12 routes over 3 graphs of 3, 4 and 5
            // routes split 6 + 6 and 4 + 4 + 4 inside graph 1; one graph's 7 routes, 4 + 3…
            for n in [1, 2, 3, 5] {
                let remote = remote(&data, n, &config, &config).unwrap();
                assert_same(&local, &remote, &format!("{name} {algorithm:?} {n} shards"));
            }
        }
    }
}

#[test]
fn tabular_horizon_shards_equal_local() {
    let data = read_dataset("examples/tabular.json".as_ref()).unwrap();
    let config = TrainConfig {
        learner: mmp::train::FlatOptions {
            iterations: Some(30),
            ..Default::default()
        }
        .learner()
        .unwrap(),
        horizon: Some(12),
        ..Default::default()
    };
    let local = train(&data, &config, &mut Silent).unwrap().model;
    assert_same(
        &local,
        &remote(&data, 2, &config, &config).unwrap(),
        "unrolled",
    );
}

#[test]
fn shards_read_from_a_manifest_equal_shards_cut_in_memory() {
    let data = nav();
    let Dataset::Grid(g) = &data else {
        unreachable!()
    };
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("manifest.json");
    mmp::io::grid::write_grid(&manifest, g).unwrap();
    let header = DatasetHeader::read(&manifest).unwrap();
    assert_eq!(header, DatasetHeader::of(&data));
    let config = TrainConfig::default();
    let w: Vec<f64> = (0..=g.dim()).map(|j| 1.0 + 0.1 * j as f64).collect();
    let mut first = 0;
    for r in header.split(2) {
        let read = Shard::read(&manifest, r.clone(), first, &config).unwrap();
        let cut = Shard::new(&part(&data, r.clone()), r, first, &config).unwrap();
        assert_eq!(read.plan(&w).unwrap(), cut.plan(&w).unwrap());
        assert_eq!(read.expert_counts(), cut.expert_counts());
        first += read.n_examples();
    }
}

#[test]
fn graph_shards_read_from_a_file_equal_shards_cut_in_memory() {
    let data = roads();
    let Dataset::Graph(g) = &data else {
        unreachable!()
    };
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("graphs.json");
    mmp::io::graph::write_graph_dataset(&manifest, g).unwrap();
    let header = DatasetHeader::read(&manifest).unwrap();
    assert_eq!(header, DatasetHeader::of(&data));
    assert_eq!(header.routes_per_graph, vec![3, 4, 5]);
    assert_eq!(header.examples_per_part, vec![1; 12]);
    let config = TrainConfig::default();
    let w: Vec<f64> = (0..=g.dim()).map(|j| 1.0 + 0.1 * j as f64).collect();
    let mut first = 0;
    for r in header.split(5) {
        let read = Shard::read(&manifest, r.clone(), first, &config).unwrap();
        let cut = Shard::new(&part(&data, r.clone()), r.clone(), first, &config).unwrap();
        assert_eq!(read.n_examples(), r.len());
        assert_eq!(read.plan(&w).unwrap(), cut.plan(&w).unwrap());
        assert_eq!(read.expert_counts(), cut.expert_counts());
        first += read.n_examples();
    }
    assert_eq!(first, 12);
    let err = Shard::read(&manifest, 10..13, 10, &config)
        .unwrap_err()
        .to_string();
    assert!(err.contains("10..13") && err.contains("12 routes"), "{err}");
}

#[test]
fn a_route_shard_names_graphs_and_routes_as_in_the_whole_dataset() {
    let Dataset::Graph(g) = roads() else {
        unreachable!()
    };
    // routes 5..10: graph 1's routes 2 and 3, then graph 2's routes 0..3
    let p = graph_part(g.clone(), 5..10).unwrap();
    assert_eq!(
        p.origin(),
        mmp::data::GraphPartOrigin { graph: 1, route: 2 }
    );
    assert_eq!(p.graphs.len(), 2);
    assert_eq!(p.graphs[0].routes, g.graphs[1].routes[2..4].to_vec());
    assert_eq!(p.graphs[1].routes, g.graphs[2].routes[..3].to_vec());
    let origins: Vec<_> = (0..5).map(|i| p.example_origin(i).unwrap()).collect();
    assert_eq!(origins, vec![(1, 2), (1, 3), (2, 0), (2, 1), (2, 2)]);
    // a bad route in a part is named by its place in the whole dataset
    let mut graphs = p.graphs.clone();
    graphs[0].routes[1] = vec![usize::MAX];
    let err = GraphDataset::new_part(p.origin(), p.feature_names.clone(), graphs)
        .unwrap_err()
        .to_string();
    assert!(err.contains("graphs[1].routes[3]"), "{err}");
    let mut graphs = p.graphs.clone();
    graphs[1].routes[2] = vec![usize::MAX];
    let err = GraphDataset::new_part(p.origin(), p.feature_names.clone(), graphs)
        .unwrap_err()
        .to_string();
    assert!(err.contains("graphs[2].routes[2]"), "{err}");
    // waypoint data are refused before any shard is built
    let err = graph_part(g.sparsified(4), 0..2).unwrap_err().to_string();
    assert!(err.contains("waypoints"), "{err}");
}

#[test]
fn a_shard_that_cannot_load_names_the_map() {
    let Dataset::Grid(g) = nav() else {
        unreachable!()
    };
    let dir = tempfile::tempdir().unwrap();
    let manifest = dir.path().join("manifest.json");
    mmp::io::grid::write_grid(&manifest, &g).unwrap();
    std::fs::remove_file(dir.path().join("map2.npy")).unwrap();
    let config = TrainConfig::default();
    // the shard without map 2 loads; the one with it names it
    assert!(Shard::read(&manifest, 0..2, 0, &config).is_ok());
    let err = Shard::read(&manifest, 2..3, 4, &config)
        .unwrap_err()
        .to_string();
    assert!(err.contains("map2.npy"), "{err}");
    let err = Shard::read(&manifest, 2..5, 4, &config)
        .unwrap_err()
        .to_string();
    assert!(err.contains("2..5") && err.contains("3 maps"), "{err}");
}

#[test]
fn split_covers_every_part_once_and_balances_examples() {
    let header = DatasetHeader {
        kind: mmp::model::ModelKind::Grid,
        feature_names: vec!["a".into()],
        connectivity: Some(8),
        examples_per_part: vec![3, 0, 1, 4, 4, 0, 2, 2],
        routes_per_graph: Vec::new(),
        tabular_loss: None,
        waypoints: false,
    };
    for n in 1..=10 {
        let s = header.split(n);
        assert_eq!(s.len(), n.min(8), "{n}: {s:?}");
        assert_eq!(s.first().unwrap().start, 0);
        assert_eq!(s.last().unwrap().end, 8);
        for w in s.windows(2) {
            assert_eq!(w[0].end, w[1].start, "{n}: {s:?}");
        }
        assert!(s.iter().all(|r| !r.is_empty()), "{n}: {s:?}");
    }
    // 16 examples split exactly where balance is possible: 8 + 8, and 4 × 4 (by hand: the
    // prefix sums 3, 3, 4, 8, 12, 12, 14, 16 reach each share at these parts)
    let count = |r: &Range<usize>| header.examples_per_part[r.clone()].iter().sum::<usize>();
    assert_eq!(header.split(2), vec![0..4, 4..8]);
    assert_eq!(header.split(4), vec![0..3, 3..4, 4..5, 5..8]);
    assert!(header.split(4).iter().all(|r| count(r) == 4));
    // three shards: no contiguous split beats the largest shard's count
    let three = header.split(3);
    let largest = three.iter().map(count).max().unwrap();
    let best = (1..8)
        .flat_map(|a| (a + 1..8).map(move |b| (a, b)))
        .map(|(a, b)| count(&(0..a)).max(count(&(a..b))).max(count(&(b..8))))
        .min()
        .unwrap();
    assert_eq!(largest, best, "{three:?}");
}

#[test]
fn remote_refuses_learners_and_modes_it_cannot_distribute() {
    let data = nav();
    for (config, option) in [
        (
            TrainConfig {
                learner: mmp::train::FlatOptions {
                    algorithm: Some(Algorithm::Qp),
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..Default::default()
            },
            "algorithm:",
        ),
        (
            TrainConfig {
                learner: mmp::train::FlatOptions {
                    algorithm: Some(Algorithm::Subgradient),
                    mode: Some(mmp::learn::subgradient::Mode::Online),
                    ..Default::default()
                }
                .learner()
                .unwrap(),
                ..Default::default()
            },
            "mode:",
        ),
        (
            TrainConfig {
                select: Some(Default::default()),
                ..Default::default()
            },
            "select:",
        ),
    ] {
        let err = remote(&data, 2, &TrainConfig::default(), &config)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with(option), "{option}: {err}");
    }
}
