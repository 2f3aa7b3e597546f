#!/usr/bin/env python3
"""Success rate and value of a learned FrozenLake model's greedy policy, against the optimum.

    python3 bench/frozenlake/evaluate.py DATASET.json MODEL.json [MODEL.json ...]

The learned reward of (s, a) is w·f(s, a) (the dataset's features); its greedy policy is found
by value iteration on the dataset's own MDP, then scored under the true reward (1 on reaching
the goal: the second feature, the expected one-hot of reward 1) with the dataset's discount:
the value from the start state, and the probability of ever reaching the goal (undiscounted).
"""
import json
import sys

import numpy as np


def solve(T, reward, gamma, terminal, iters=100_000):
    n_s, n_a = reward.shape
    v = np.zeros(n_s)
    for _ in range(iters):
        q = reward + gamma * np.einsum("san,n->sa", T, v)
        q[terminal] = 0.0
        nv = q.max(axis=1)
        nv[terminal] = 0.0
        if np.max(np.abs(nv - v)) < 1e-12:
            break
        v = nv
    return q.argmax(axis=1)


def evaluate(T, reward, gamma, policy, terminal, start):
    n_s = T.shape[0]
    P = T[np.arange(n_s), policy]
    r = reward[np.arange(n_s), policy]
    P[terminal] = 0.0
    r[terminal] = 0.0
    return np.linalg.solve(np.eye(n_s) - gamma * P, r)[start]


def main():
    ds = json.load(open(sys.argv[1]))
    e = ds["examples"][0]
    n_s, n_a, gamma = e["n_states"], e["n_actions"], e["discount"]
    terminal = e["terminals"][0]
    T = np.zeros((n_s, n_a, n_s))
    for s, a, s2, p in e["transitions"]:
        T[s, a, s2] += p
    F = np.array(e["features"]).reshape(n_s, n_a, -1)
    true = F[:, :, 1]
    start = e["demos"][0][0][0]
    best = evaluate(T, true, gamma, solve(T, true, gamma, terminal), terminal, start)
    succ_best = evaluate(T, true, 1.0 - 1e-12, solve(T, true, gamma, terminal), terminal, start)
    print(f"optimal policy: value {best:.4f}, success {succ_best:.3f}")
    for path in sys.argv[2:]:
        m = json.load(open(path))
        w = np.array(m["weights"])
        pol = solve(T, F @ w, gamma, terminal)
        v = evaluate(T, true, gamma, pol, terminal, start)
        succ = evaluate(T, true, 1.0 - 1e-12, pol, terminal, start)
        print(f"{path}: {m['algorithm']} λ {m['lambda']} loss scale {m['loss']['scale']}: "
              f"value {v:.4f} ({100 * v / best:.1f} % of optimal), success {succ:.3f}")


if __name__ == "__main__":
    main()
