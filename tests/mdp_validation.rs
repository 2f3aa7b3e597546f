#![allow(clippy::needless_range_loop)]
//! Every validation error of the MDP builder, the features and grid worlds.

use mmp::mdp::gridworld::GridWorld;
use mmp::mdp::{Features, MdpBuilder, MdpError};

fn base() -> MdpBuilder {
    MdpBuilder::new(2)
        .discount(0.9)
        .transition(0, 0, 1, 1.0)
        .transition(1, 0, 0, 1.0)
}

#[test]
fn valid_mdp_builds() {
    let m = base().build().unwrap();
    assert_eq!((m.n_states(), m.n_rows(), m.n_transitions()), (2, 2, 2));
    assert!(m.is_deterministic());
    assert_eq!(m.start(), &[0.5, 0.5]);
    assert_eq!(m.row_of(1, 0), Some(1));
    assert_eq!(m.state_of_row(1), 1);
}

#[test]
fn every_builder_error() {
    use MdpError::*;
    let e = |b: MdpBuilder| b.build().unwrap_err();
    assert_eq!(e(MdpBuilder::new(0)), NoStates);
    assert!(matches!(e(base().discount(0.0)), Discount(_)));
    assert!(matches!(e(base().discount(1.5)), Discount(_)));
    assert!(matches!(e(base().discount(f64::NAN)), Discount(_)));
    assert_eq!(e(base().discount(1.0)), UndiscountedWithoutTerminals);
    // γ = 1 with a terminal that state 0 cannot reach
    let b = MdpBuilder::new(3)
        .terminal(2)
        .transition(0, 0, 0, 1.0)
        .transition(1, 0, 2, 1.0);
    assert_eq!(e(b), TerminalUnreachable { state: 0 });
    assert!(matches!(
        e(base().transition(5, 0, 0, 1.0)),
        StateOutOfRange { state: 5, .. }
    ));
    assert!(matches!(
        e(base().terminal(9)),
        StateOutOfRange { state: 9, .. }
    ));
    assert!(matches!(
        e(base().transition(0, 1, 7, 1.0)),
        NextStateOutOfRange {
            state: 0,
            action: 1,
            next: 7,
            ..
        }
    ));
    assert!(matches!(
        e(base().n_actions(1).transition(0, 3, 0, 1.0)),
        ActionOutOfRange {
            state: 0,
            action: 3,
            ..
        }
    ));
    assert!(matches!(
        e(base().transition(0, 1, 0, -0.5).transition(0, 1, 1, 1.5)),
        BadProbability {
            state: 0,
            action: 1,
            ..
        }
    ));
    assert!(matches!(
        e(base().transition(0, 1, 0, f64::INFINITY)),
        BadProbability { .. }
    ));
    assert!(matches!(
        e(base().transition(1, 1, 0, 0.5)),
        RowSum {
            state: 1,
            action: 1,
            ..
        }
    ));
    let b = MdpBuilder::new(2).discount(0.9).transition(0, 0, 1, 1.0);
    assert_eq!(e(b), NoActions { state: 1 });
    assert!(matches!(
        e(base().terminal(1)),
        TerminalWithActions {
            state: 1,
            action: 0
        }
    ));
    assert!(matches!(
        e(base().start(vec![1.0])),
        StartLength {
            len: 1,
            n_states: 2
        }
    ));
    assert!(matches!(
        e(base().start(vec![-0.5, 1.5])),
        StartEntry { state: 0, .. }
    ));
    assert!(matches!(e(base().start(vec![0.5, 0.4])), StartSum { .. }));
}

#[test]
fn probabilities_within_tolerance_are_accepted() {
    let m = base()
        .transition(1, 1, 0, 0.5 + 4e-7)
        .transition(1, 1, 1, 0.5)
        .build();
    assert!(m.is_ok());
}

#[test]
fn feature_errors() {
    assert!(matches!(
        Features::new(3, 2, vec![0.0; 5]),
        Err(MdpError::FeatureRows { expected: 3, .. })
    ));
    assert!(matches!(
        Features::new(2, 2, vec![0.0, 1.0, f64::NAN, 0.0]),
        Err(MdpError::FeatureNotFinite { row: 1, col: 0, .. })
    ));
    let f = Features::new(2, 2, vec![1.0, 2.0, 3.0, 4.0]).unwrap();
    assert_eq!(f.dot(&[1.0, 1.0]), vec![3.0, 7.0]);
    assert_eq!(f.weighted_sum(&[1.0, 0.5]), vec![2.5, 4.0]);
}

#[test]
fn gridworld_errors() {
    let says = |r: Result<GridWorld, MdpError>, words: &[&str]| {
        let e = r.map(|_| ()).expect_err("refused").to_string();
        for w in words {
            assert!(e.contains(w), "{w:?} missing from {e:?}");
        }
    };
    says(GridWorld::new(vec![], &[], 1.0, 0.0), &["non-empty"]);
    says(
        GridWorld::new(vec![vec![1.0, 2.0], vec![1.0]], &[], 1.0, 0.0),
        &["row 1", "1 entries", "row 0 has 2"],
    );
    says(
        GridWorld::new(vec![vec![f64::NAN]], &[], 1.0, 0.0),
        &["rewards[0][0]", "not finite"],
    );
    says(
        GridWorld::new(vec![vec![1.0]], &[(0, 3)], 1.0, 0.0),
        &["terminals[0]", "[0, 3]", "1×1"],
    );
    says(
        GridWorld::new(vec![vec![1.0]], &[], 1.0, 1.5),
        &["slip 1.5"],
    );
    // γ = 1 without terminals fails when turned into an MDP
    let w = GridWorld::new(vec![vec![-1.0, -1.0]], &[], 1.0, 0.0).unwrap();
    assert_eq!(
        w.to_mdp().unwrap_err(),
        MdpError::UndiscountedWithoutTerminals
    );
}
