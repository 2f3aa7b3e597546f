//! One protocol for every learner (`train::Fit`, reached through `train::LearnerParams`):
//! each reports its iterations to the observer and stops after the first when the observer
//! asks; the QP stops when `poll` asks; learners without a box refuse one instead of
//! ignoring it; a learner that cannot resume refuses a state.

use mmp::learn::{Bounds, Control, GridExample, GridLoss, IterationRecord, LearnError, Observer};
use mmp::learn::{LearnerState, TabularExample};
use mmp::nav::{generate_dataset, NavSynth};
use mmp::train::{
    Algorithm, Examples, LearnerParams, LearnerSnapshot, Problem, ProjectionOptions, TrainError,
};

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

const ALL: [Algorithm; 6] = [
    Algorithm::Bundle,
    Algorithm::Subgradient,
    Algorithm::Qp,
    Algorithm::MaxEnt,
    Algorithm::Projection,
    Algorithm::Learch,
];

/// Every learner with its defaults (λ fixed: the seam fits, it does not choose λ);
/// projection with ε small enough to need more than one round.
fn learner(a: Algorithm) -> LearnerParams {
    match LearnerParams::from(a).with_lambda(0.01) {
        LearnerParams::Projection(_) => LearnerParams::Projection(ProjectionOptions {
            iterations: 30,
            tolerance: 1e-9,
        }),
        p => p,
    }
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

fn problem<'a>(examples: Examples<'a>, bounds: &'a Bounds) -> Problem<'a> {
    Problem {
        examples,
        bounds,
        horizon: None,
    }
}

#[test]
fn every_learner_reports_and_stops_on_request() {
    let ex = tabular();
    let free = Bounds::free(ex[0].features().dim());
    let (gex, gb) = grid();
    for a in ALL {
        let p = learner(a);
        p.validate().unwrap();
        let mut runs = vec![("tabular", problem(Examples::Tabular(&ex), &free))];
        if a != Algorithm::Projection {
            runs.push(("grid", problem(Examples::Grid(&gex), &gb)));
        }
        for (kind, pr) in runs {
            let what = format!("{} ({kind})", a.name());
            let mut o = StopAtFirst::default();
            let fit = p.as_fit().fit(pr, &mut o);
            if a == Algorithm::Qp {
                // the QP has no iterations of ours: it asks poll() before the solve and every
                // 50 ms during it, and stops with Interrupted (`tests/reliability.rs` stops a
                // long solve)
                match fit {
                    Err(TrainError::Learn(LearnError::Interrupted(0))) => assert_eq!(o.polls, 1),
                    other => panic!("{what} went on after the observer said stop: {other:?}"),
                }
                continue;
            }
            let fit = fit.unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!(o.seen, 1, "{what} went on after the observer said stop");
            assert!(fit.report.iterations <= 1, "{what}: {:?}", fit.report);
            assert_eq!(
                fit.report.certificate.is_some(),
                p.resumable(),
                "{what}: the iterative MMP learners certify their gap"
            );
        }
    }
}

#[test]
fn learners_without_a_box_refuse_one_and_only_resumable_ones_take_a_state() {
    let ex = tabular();
    let d = ex[0].features().dim();
    let boxed = Bounds {
        lower: vec![0.0; d],
        upper: vec![f64::INFINITY; d],
    };
    for a in [Algorithm::MaxEnt, Algorithm::Projection, Algorithm::Learch] {
        let mut o = StopAtFirst::default();
        let e = learner(a)
            .as_fit()
            .fit(problem(Examples::Tabular(&ex), &boxed), &mut o)
            .expect_err("a box must be refused")
            .to_string();
        assert!(e.contains("Bounds::free"), "{e}");
        assert_eq!(o.seen, 0, "{}: refused before any work", a.name());
    }
    let free = Bounds::free(d);
    let state = LearnerSnapshot::Subgradient(LearnerState::new(vec![0.0; d], 0));
    for a in ALL {
        let p = learner(a);
        let got = p.as_fit().resume(
            problem(Examples::Tabular(&ex), &free),
            state.clone(),
            &mut mmp::learn::Silent,
        );
        match a {
            // a subgradient state continues the subgradient method; the bundle method
            // refuses another learner's state
            Algorithm::Subgradient => assert!(got.is_ok(), "{got:?}"),
            _ => {
                let e = got.expect_err("a state it cannot use").to_string();
                assert!(
                    e.contains("checkpoint") || e.contains("state"),
                    "{}: {e}",
                    a.name()
                );
            }
        }
    }
}
