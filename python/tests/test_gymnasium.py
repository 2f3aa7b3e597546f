"""Tabular datasets from gymnasium toy-text environments (FrozenLake, CliffWalking, Taxi).
gymnasium is a hard requirement of this module: `pip install "./python[test]"` brings it,
and a missing environment is a failure, not a skip."""

import gymnasium as gym
import numpy as np
import pytest

import mmp
from mmp import _gym


def expert(env, discount):
    rows, S, A, F, values = _gym.transition_table(env)
    true_reward = (F @ values).reshape(S + 1, A)
    _, policy = mmp.solve(rows, true_reward, discount, terminals=np.array([S]))
    return rows, S, A, F, policy


def rollout(env, policy, episodes, seed):
    demos, returns = [], []
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        demo, ret = [], 0.0
        for _ in range(200):
            a = int(policy[obs])
            demo.append((int(obs), a))
            obs, r, terminated, truncated, _ = env.step(a)
            ret += r
            if terminated or truncated:
                break
        demos.append(demo)
        returns.append(ret)
    return demos, float(np.mean(returns))


def make(name, **kw):
    for version in ("v4", "v3", "v2", "v1", "v0"):
        try:
            return gym.make(f"{name}-{version}", **kw)
        except gym.error.Error:
            continue
    raise AssertionError(f"{name} is not in this gymnasium ({gym.__version__})")


@pytest.mark.parametrize(
    "name, kw, learners",
    [
        # one start state, identical features for a step and for falling into a hole: MMP's
        # structured hinge is satisfied by the other goal paths and leaves the hole cheap
        # (BENCHMARKS.md); MaxEnt's likelihood recovers the goal
        ("FrozenLake", {"is_slippery": False}, ["maxent"]),
        ("CliffWalking", {}, ["bundle", "maxent"]),
        ("Taxi", {}, ["bundle", "maxent"]),
    ],
)
def test_gymnasium_rewards_reproduce_the_expert(name, kw, learners):
    env = make(name, **kw)
    discount = 0.95
    rows, S, A, F, policy = expert(env, discount)
    demos, expert_return = rollout(env, policy, 10, 0)
    ds = mmp.TabularDataset.from_gymnasium(env, demos, discount=discount)
    assert ds.shape() == (S + 1, A, F.shape[1])  # the absorbing terminal numbered S
    for algo in learners:
        model = mmp.train(ds, algo=algo)
        learned = model.reward(F).reshape(S + 1, A)
        _, greedy = mmp.solve(rows, learned, discount, terminals=np.array([S]))
        _, learned_return = rollout(env, greedy, 10, 0)
        assert learned_return >= expert_return - 1e-9, (algo, learned_return, expert_return)


def test_gymnasium_features_make_the_true_reward_representable():
    env = make("Taxi")
    rows, S, A, F, values = _gym.transition_table(env)
    P = env.unwrapped.P
    for s in range(0, S, 37):
        for a in range(A):
            expected = sum(p * r for p, _, r, _ in P[s][a])
            assert F[s * A + a] @ values == pytest.approx(expected)
    # every (s, a) row block is P[s][a] with each done transition sent to the absorbing
    # terminal S: probabilities merged per successor, nothing else
    table = {}
    for s_, a_, s2, p in rows:
        key = (int(s_), int(a_))
        table.setdefault(key, {})
        table[key][int(s2)] = table[key].get(int(s2), 0.0) + p
    for s in range(S):
        for a in range(A):
            expected = {}
            for p, s2, _, done in P[s][a]:
                nxt = S if done else int(s2)
                expected[nxt] = expected.get(nxt, 0.0) + p
            got = table[(s, a)]
            assert got.keys() == expected.keys(), (s, a, got, expected)
            for k in got:
                assert got[k] == pytest.approx(expected[k]), (s, a, k)
    assert any(S in table[k] for k in table), "no transition reaches the terminal"


def test_frozenlake_8x8_slippery_defaults_learn_the_expert_policy():
    """gymnasium's FrozenLake 8×8 (slippery), 100 expert episodes, every default: λ is
    chosen by cross-validation (the fixed 0.01 learns a policy no better than random) and
    the greedy policy of the learned reward reaches the goal nearly as often as the expert's.
    Score: (P_goal(learned) − P_goal(random)) / (P_goal(expert) − P_goal(random)), exact."""
    env = make("FrozenLake", map_name="8x8", is_slippery=True)
    discount = 0.95
    rows, S, A, F, policy = expert(env, discount)
    demos, _ = rollout(env, policy, 100, 0)
    ds = mmp.TabularDataset.from_gymnasium(env, demos, discount=discount)
    T = np.zeros((S + 1, A, S + 1))
    for s, a, s2, p in rows:
        T[int(s), int(a), int(s2)] += p
    goal = (F @ np.array([0.0, 1.0])).reshape(S + 1, A)  # the chance of reward 1 (the goal)

    def p_goal(pi):  # pi: (S+1, A) action probabilities; undiscounted, from state 0
        P = np.einsum("sa,san->sn", pi, T)
        r = (pi * goal).sum(axis=1)
        P[S], r[S] = 0.0, 0.0
        return np.linalg.solve(np.eye(S + 1) - P, r)[0]

    def greedy(reward):
        _, pi = mmp.solve(rows, reward, discount, terminals=np.array([S]))
        out = np.zeros((S + 1, A))
        out[np.arange(S), np.asarray(pi)[:S]] = 1.0
        return out

    random, best = p_goal(np.full((S + 1, A), 1.0 / A)), p_goal(greedy(goal))
    model = mmp.train(ds)
    assert model.lambda_choice == "automatic cross-validation"
    score = (p_goal(greedy(model.reward(F).reshape(S + 1, A))) - random) / (best - random)
    assert score >= 0.85, (model.lam, score)
    # the fixed λ = 0.01 learns a model that disagrees with the demonstrations: a warning
    # says what to try
    with pytest.warns(UserWarning, match="disagrees with most of the demonstrations; try choosing λ"):
        fixed = mmp.train(ds, lam=0.01)
    assert fixed.lambda_choice == "given"
    assert (p_goal(greedy(fixed.reward(F).reshape(S + 1, A))) - random) / (best - random) < 0.2
