#!/usr/bin/env python3
"""Writes gymnasium's FrozenLake 8x8 (slippery) as an mmp-tabular/1 dataset.

States are the env's observation ids 0..63; every transition that gymnasium marks `done`
goes to one absorbing terminal, state 64. Features of (s, a): the expected one-hot of the
distinct reward values {0, 1} (so the true reward, 1 on reaching the goal, is w = (0, 1)).
Demonstrations: `--episodes` episodes of the optimal policy (value iteration on the env's
own `P` table with discount `--discount`), played through the env's `step` with seeds
0, 1, 2, ...

    pip install gymnasium
    python3 bench/frozenlake/make_dataset.py --out frozenlake.json
    mmp train frozenlake.json -o model.json --loss-scale 0.01
"""
import argparse
import json

import gymnasium as gym
import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--discount", type=float, default=0.99)
    args = ap.parse_args()

    env = gym.make("FrozenLake-v1", map_name="8x8", is_slippery=True, max_episode_steps=10_000)
    P = env.unwrapped.P
    n_s, n_a = int(env.observation_space.n), int(env.action_space.n)
    terminal = n_s
    rewards = sorted({r for s in P for a in P[s] for (_, _, r, _) in P[s][a]})
    transitions, features = [], []
    for s in range(n_s):
        for a in range(n_a):
            f = [0.0] * len(rewards)
            merged = {}
            for p, s2, r, done in P[s][a]:
                f[rewards.index(r)] += float(p)
                nxt = terminal if done else s2
                merged[nxt] = merged.get(nxt, 0.0) + p
            transitions += [[s, a, int(nxt), float(p)] for nxt, p in sorted(merged.items())]
            features.append(f)
    features += [[0.0] * len(rewards)] * n_a  # the terminal's rows are not used

    # the optimal policy under the env's reward
    q = np.zeros((n_s, n_a))
    v = np.zeros(n_s + 1)
    for _ in range(100_000):
        for s in range(n_s):
            for a in range(n_a):
                q[s, a] = sum(p * (r + (0.0 if done else args.discount * v[s2]))
                              for p, s2, r, done in P[s][a])
        nv = np.append(q.max(axis=1), 0.0)
        if np.max(np.abs(nv - v)) < 1e-12:
            break
        v = nv
    policy = q.argmax(axis=1)

    demos = []
    for k in range(args.episodes):
        obs, _ = env.reset(seed=k)
        obs = int(obs)
        episode, done = [], False
        while not done:
            a = int(policy[obs])
            episode.append([int(obs), a])
            obs, r, terminated, truncated, _ = env.step(a)
            obs = int(obs)
            done = terminated or truncated
        demos.append(episode)

    ds = {
        "format": "mmp-tabular/1",
        "loss": {"kind": "state", "scale": 1.0},
        "examples": [{
            "n_states": n_s + 1,
            "n_actions": n_a,
            "transitions": transitions,
            "features": features,
            "discount": args.discount,
            "terminals": [terminal],
            "demos": demos,
        }],
    }
    with open(args.out, "w") as f:
        json.dump(ds, f)
    print(f"wrote {args.out}: {n_s + 1} states, {len(demos)} episodes, "
          f"mean length {np.mean([len(d) for d in demos]):.1f}, rewards {rewards}, "
          f"optimal start value {v[0]:.4f} (discount {args.discount})")


if __name__ == "__main__":
    main()
