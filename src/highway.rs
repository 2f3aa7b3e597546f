//! Highway driving, after the seeds' "Car driving" and "Bad driver" examples (Abbeel & Ng).
//!
//! A road of 3 lanes with a shoulder on each side (positions 0..=4, 0 and 4 are shoulders)
//! and slower traffic: the traffic ahead is a fixed pattern of `period` rows that the ego car
//! overtakes one row per step, so a state is (ego position, phase of the pattern). Actions:
//! move left, keep, move right (ids 0, 1, 2); a lane change succeeds with probability
//! 1 − slip and otherwise the car keeps its position. Features of a state: one indicator per
//! position (5), on the shoulder, collision (a car in the ego's cell), tailgating (a car in
//! the row just ahead in the same position). γ = 0.9.

use crate::learn::{Demo, LossKind, TabularExample};
use crate::mdp::{Features, Mdp, MdpBuilder};
use crate::plan::{visitation, Planner, Policy, ValueIteration};
use crate::rng::Rng;
use crate::synth::rollout;

/// Road positions: 0 and 4 are shoulders, 1–3 lanes.
pub const POSITIONS: usize = 5;
/// Feature names in order.
pub const FEATURES: [&str; 8] = [
    "pos0",
    "pos1",
    "pos2",
    "pos3",
    "pos4",
    "shoulder",
    "collision",
    "tailgating",
];

/// The road and its traffic.
#[derive(Debug, Clone)]
pub struct Highway {
    /// Rows of the traffic pattern before it repeats.
    pub period: usize,
    /// traffic[row][position]: a slower car there.
    pub traffic: Vec<[bool; POSITIONS]>,
    /// The driving MDP.
    pub mdp: Mdp,
    /// Its features ([`FEATURES`]) per state-action row.
    pub features: Features,
}

/// Which driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Driver {
    /// Avoids collisions, the shoulder and tailgating; prefers the right lane.
    Good,
    /// Seeks collisions and drives on the shoulder.
    Bad,
}

impl Driver {
    /// The driver's reward weights over [`FEATURES`].
    pub fn weights(self) -> Vec<f64> {
        match self {
            Driver::Good => vec![0.0, 0.0, 0.2, 0.5, 0.0, -3.0, -10.0, -1.0],
            Driver::Bad => vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 5.0, 0.0],
        }
    }
    /// `good` or `bad`.
    pub fn name(self) -> &'static str {
        match self {
            Driver::Good => "good",
            Driver::Bad => "bad",
        }
    }
}

/// Why a road cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HighwayError {
    #[error("period {0}: the traffic pattern needs at least 2 rows")]
    /// A traffic period below 2 rows.
    Period(usize),
    #[error("period {0}: more than 1000000 rows of traffic would not fit in memory")]
    /// A traffic period too large for memory.
    PeriodTooLarge(usize),
    #[error("slip {0}: must be in [0, 1)")]
    /// A slip probability outside [0, 1).
    Slip(f64),
}

impl Highway {
    /// A road with a seeded traffic pattern of `period` rows (about one car in three rows
    /// per lane, none on the shoulders); a lane change fails with probability `slip`.
    /// Errors: `period` < 2 (or > 10⁶), `slip` outside [0, 1).
    pub fn new(period: usize, slip: f64, seed: u64) -> Result<Highway, HighwayError> {
        if period < 2 {
            return Err(HighwayError::Period(period));
        }
        if period > 1_000_000 {
            return Err(HighwayError::PeriodTooLarge(period));
        }
        if !(0.0..1.0).contains(&slip) {
            return Err(HighwayError::Slip(slip));
        }
        let mut rng = Rng(seed ^ 0x4A1D);
        let mut traffic: Vec<[bool; POSITIONS]> = (0..period)
            .map(|_| {
                let mut row = [false; POSITIONS];
                for lane in row.iter_mut().take(4).skip(1) {
                    *lane = rng.uniform() < 0.3;
                }
                row
            })
            .collect();
        traffic[0][2] = false; // the start (middle lane, phase 0) is free
        let n = POSITIONS * period;
        let state = |pos: usize, phase: usize| phase * POSITIONS + pos;
        let mut b = MdpBuilder::new(n).n_actions(3).discount(0.9);
        for phase in 0..period {
            let next = (phase + 1) % period;
            for pos in 0..POSITIONS {
                for a in 0..3u32 {
                    let target =
                        (pos as isize + a as isize - 1).clamp(0, POSITIONS as isize - 1) as usize;
                    if target == pos {
                        b.push_transition(state(pos, phase), a, state(pos, next), 1.0);
                    } else {
                        b.push_transition(state(pos, phase), a, state(target, next), 1.0 - slip);
                        if slip > 0.0 {
                            b.push_transition(state(pos, phase), a, state(pos, next), slip);
                        }
                    }
                }
            }
        }
        let mdp = b.build().expect("valid highway MDP");
        let mut data = Vec::with_capacity(mdp.n_rows() * FEATURES.len());
        for x in 0..n {
            let (phase, pos) = (x / POSITIONS, x % POSITIONS);
            let mut f = [0.0; 8];
            f[pos] = 1.0;
            f[5] = (pos == 0 || pos == POSITIONS - 1) as u8 as f64;
            f[6] = traffic[phase][pos] as u8 as f64;
            f[7] = traffic[(phase + 1) % period][pos] as u8 as f64;
            for _ in mdp.rows(x) {
                data.extend_from_slice(&f);
            }
        }
        let features = Features::new(mdp.n_rows(), FEATURES.len(), data).expect("finite");
        Ok(Highway {
            period,
            traffic,
            mdp,
            features,
        })
    }

    /// The optimal policy for reward weights `w` and its feature expectations from the start
    /// (middle lane, phase 0).
    pub fn drive(&self, w: &[f64]) -> (Vec<Option<usize>>, Vec<f64>) {
        let mdp = self.start_mdp();
        let plan = ValueIteration::default()
            .plan(&mdp, &self.features.dot(w))
            .expect("solvable");
        let mu = visitation(
            &mdp,
            &Policy::Deterministic(plan.policy.clone()),
            &Default::default(),
        )
        .expect("flow");
        (plan.policy, self.features.weighted_sum(&mu))
    }

    fn start_mdp(&self) -> Mdp {
        let mut s = vec![0.0; self.mdp.n_states()];
        s[2] = 1.0; // middle lane, phase 0
        self.mdp.with_start(s).expect("point start")
    }

    /// Demonstrations by `driver`: `count` rollouts of `len` steps from the start.
    pub fn demos(&self, driver: Driver, count: usize, len: usize, seed: u64) -> Vec<Demo> {
        let (policy, _) = self.drive(&driver.weights());
        let mut rng = Rng(seed);
        (0..count)
            .map(|_| rollout(&self.mdp, &policy, 2, len, &mut rng))
            .collect()
    }

    /// A learner example from demonstrations (start: the demos' first state; the action loss,
    /// which measured closer style matches than the state loss here).
    pub fn example(&self, demos: &[Demo]) -> TabularExample {
        TabularExample::from_demos(
            self.mdp.clone(),
            self.features.clone(),
            demos,
            None,
            LossKind::Action,
            1.0,
            1.0,
        )
        .expect("valid demos")
    }

    /// A terminal rendering of `steps` steps driven by `policy` from the start: one line per
    /// step (time runs downwards), `|` the lane edges, `:` shoulders, `#` slower cars, `A` the
    /// ego car, `X` a collision.
    pub fn render(&self, policy: &[Option<usize>], steps: usize, seed: u64) -> String {
        let mut rng = Rng(seed);
        let mut x = 2usize;
        let mut out = String::new();
        for _ in 0..steps {
            let (phase, pos) = (x / POSITIONS, x % POSITIONS);
            let cell = |p: usize| {
                let car = self.traffic[phase][p];
                if p == pos {
                    if car {
                        'X'
                    } else {
                        'A'
                    }
                } else if car {
                    '#'
                } else if p == 0 || p == POSITIONS - 1 {
                    ':'
                } else {
                    ' '
                }
            };
            let line = format!("{}|{}{}{}|{}", cell(0), cell(1), cell(2), cell(3), cell(4));
            out.push_str(&line);
            out.push('\n');
            let sa = policy[x].expect("no terminals");
            x = crate::synth::sample_next(&self.mdp, sa, &mut rng);
        }
        out
    }
}
