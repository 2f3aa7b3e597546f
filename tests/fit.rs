//! One protocol for every learner: each reports its iterations to the observer and stops
//! after the first when the observer asks; the QP stops when `poll` asks; learners without
//! a box refuse one instead of ignoring it.

use mmp::learn::bundle::BundleParams;
use mmp::learn::learch::LearchParams;
use mmp::learn::maxent::MaxEntParams;
use mmp::learn::maxent_grid::GridMaxEntParams;
use mmp::learn::projection::ProjectionParams;
use mmp::learn::qp::QpParams;
use mmp::learn::subgradient::SubgradientParams;
use mmp::learn::{Bounds, Fit, GridExample, GridLoss, LearnError, TabularExample};
use mmp::learn::{Control, IterationRecord, Observer};
use mmp::nav::{generate_dataset, NavSynth};

/// Counts the iterations it sees and stops at the first.
#[derive(Default)]
struct StopAtFirst {
    seen: usize,
    polls: usize,
}

impl Observer for StopAtFirst {
    fn observe(&mut self, r: &IterationRecord) -> Control {
        self.seen += 1;
        assert_eq!(r.iteration, 1);
        assert!(r.objective.is_finite());
        Control::Stop
    }
    fn poll(&mut self) -> Control {
        self.polls += 1;
        Control::Stop
    }
}

fn stops_after_one<E, L: Fit<E>>(what: &str, l: &L, ex: &[E], b: &Bounds) {
    let mut o = StopAtFirst::default();
    l.fit_with(ex, b, &mut o)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(o.seen, 1, "{what} went on after the observer said stop");
}

fn tabular() -> Vec<TabularExample> {
    mmp::io::tabular::read_tabular("examples/tabular.json".as_ref())
        .unwrap()
        .examples(None, None)
        .unwrap()
}

fn grid() -> (Vec<GridExample>, Bounds) {
    let ds = generate_dataset(&NavSynth {
        size: 32,
        maps: 1,
        paths: 2,
        seed: 3,
        ..Default::default()
    })
    .unwrap();
    (
        ds.examples(GridLoss::State, 1.0).unwrap(),
        ds.bounds(1.0, 0.01),
    )
}

#[test]
fn every_learner_reports_and_stops_on_request() {
    let ex = tabular();
    let free = Bounds::free(ex[0].features().dim());
    let bundle = BundleParams::default().validate().unwrap();
    let sg = SubgradientParams::default().validate().unwrap();
    stops_after_one("bundle", &bundle, &ex, &free);
    stops_after_one("subgradient", &sg, &ex, &free);
    stops_after_one("maxent", &MaxEntParams::default(), &ex, &free);
    stops_after_one(
        "projection",
        &ProjectionParams {
            epsilon: 1e-9,
            max_iterations: 30,
        },
        &ex,
        &free,
    );
    stops_after_one("learch (tabular)", &LearchParams::default(), &ex, &free);
    let (gex, gb) = grid();
    stops_after_one("bundle (grid)", &bundle, &gex, &gb);
    stops_after_one("maxent (grid)", &GridMaxEntParams::default(), &gex, &gb);
    stops_after_one(
        "learch (grid)",
        &LearchParams::default(),
        &gex,
        &Bounds::free(gb.dim()),
    );
    // the QP has no iterations of ours: it asks poll() before the solve and every 50 ms
    // during it, and stops with Interrupted (`tests/reliability.rs` stops a long solve)
    let mut o = StopAtFirst::default();
    match QpParams::default().fit_with(&ex, &free, &mut o) {
        Err(LearnError::Interrupted(0)) => assert_eq!(o.polls, 1),
        other => panic!("qp went on after the observer said stop: {other:?}"),
    }
}

#[test]
fn learners_without_a_box_refuse_one() {
    let ex = tabular();
    let d = ex[0].features().dim();
    let boxed = Bounds {
        lower: vec![0.0; d],
        upper: vec![f64::INFINITY; d],
    };
    let mut o = StopAtFirst::default();
    for e in [
        MaxEntParams::default().fit_with(&ex, &boxed, &mut o).err(),
        ProjectionParams {
            epsilon: 1e-3,
            max_iterations: 5,
        }
        .fit_with(&ex, &boxed, &mut o)
        .err(),
        LearchParams::default().fit_with(&ex, &boxed, &mut o).err(),
    ] {
        let e = e.expect("a box must be refused").to_string();
        assert!(e.contains("Bounds::free"), "{e}");
    }
}
