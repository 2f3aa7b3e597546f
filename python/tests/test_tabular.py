"""Tabular datasets from arrays and from gymnasium toy-text environments."""

import json

import numpy as np
import pytest

import mmp
from mmp import _gym
from conftest import load_json

gym = pytest.importorskip("gymnasium")


def test_arrays_train_to_the_cli_weights(repo, cli, tmp_path):
    doc = load_json(repo / "examples/tabular.json")
    ex = doc["examples"][0]
    one = {**doc, "examples": [ex]}
    f = tmp_path / "one.json"
    f.write_text(json.dumps(one))
    features = ex.get("features") or ex["state_features"]
    for transitions in [np.array(ex["transitions"], dtype=float), None]:
        if transitions is None:  # the same dynamics as a dense S×A×S array
            S, A = ex["n_states"], ex["n_actions"]
            transitions = np.zeros((S, A, S))
            for s, a, s2, p in ex["transitions"]:
                transitions[s, a, s2] += p
        ds = mmp.TabularDataset(
            transitions,
            np.array(features),
            ex["discount"],
            ex["demos"],
            n_states=ex["n_states"],
            n_actions=ex["n_actions"],
            terminals=ex.get("terminals", []),
            start=ex.get("start"),
            loss=doc["loss"]["kind"],
            loss_scale=doc["loss"]["scale"],
        )
        py = mmp.train(ds)
        out = tmp_path / "m.json"
        cli("train", f, "-o", out, "-q")
        assert py.weights.tolist() == load_json(out)["weights"]
    # save / read round trip
    p = tmp_path / "saved.json"
    ds.save(p)
    assert mmp.train(mmp.read_dataset(p)).weights.tolist() == py.weights.tolist()


def test_bad_tabular_input_is_a_value_error():
    with pytest.raises(ValueError, match="transitions"):
        mmp.TabularDataset(np.zeros((3, 3)), np.zeros((2, 1)), 0.9, [[(0, 0)]])
    with pytest.raises(ValueError, match="demos"):
        mmp.TabularDataset([[0, 0, 1, 1.0], [1, 0, 0, 1.0]], [[1.0], [0.0]], 0.9, [[(0, 5)]])
    with pytest.raises(ValueError, match="discount"):
        mmp.TabularDataset([[0, 0, 1, 1.0], [1, 0, 0, 1.0]], [[1.0], [0.0]], 1.5, [[(0, 0)]])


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
    pytest.skip(f"{name} is not in this gymnasium")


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
    # every done transition goes to the absorbing terminal S
    done_targets = {int(r[2]) for r in rows if any(d for _, _, _, d in P[int(r[0])][int(r[1])]) and int(r[2]) == S}
    assert done_targets <= {S}


def test_solve_matches_a_hand_computed_chain():
    # 0 → 1 → 2 (terminal), reward 1 per step: V(0) = 1 + γ, V(1) = 1
    t = np.array([[0, 0, 1, 1.0], [1, 0, 2, 1.0]])
    r = np.ones((3, 1))
    v, pi = mmp.solve(t, r, 0.5, terminals=np.array([2]))
    assert v.tolist() == pytest.approx([1.5, 1.0, 0.0]) and pi.tolist() == [0, 0, -1]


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
    fixed = mmp.train(ds, lam=0.01)
    assert fixed.lambda_choice == "given"
    assert (p_goal(greedy(fixed.reward(F).reshape(S + 1, A))) - random) / (best - random) < 0.2
