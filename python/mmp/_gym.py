"""Reading a gymnasium toy-text environment's transition table (``env.unwrapped.P``)."""

from __future__ import annotations

from typing import Any, Tuple

import numpy as np


def transition_table(env: Any) -> Tuple[np.ndarray, int, int, np.ndarray, np.ndarray]:
    """(rows, S, A, features, reward values) of ``env.unwrapped.P``.

    ``rows`` are ``(s, a, s', p)`` with every ``done`` transition sent to the absorbing
    terminal ``S`` and equal successors merged; ``features`` has ``(S + 1)·A`` rows
    (``s·A + a``; the terminal's rows are zero): the expected one-hot of each distinct reward
    value, in the order of ``reward values``.
    """
    u = getattr(env, "unwrapped", env)
    P = getattr(u, "P", None)
    if not isinstance(P, dict) or not P:
        raise ValueError(
            "env: expected a toy-text environment with a transition table env.unwrapped.P "
            "(FrozenLake, Taxi, CliffWalking…)"
        )
    n_states = len(P)
    if sorted(P) != list(range(n_states)):
        raise ValueError("env.unwrapped.P: states must be numbered 0..S-1")
    n_actions = max(len(P[s]) for s in P)
    rewards = sorted({float(r) for s in P for a in P[s] for (_, _, r, _) in P[s][a]})
    index = {r: j for j, r in enumerate(rewards)}
    features = np.zeros(((n_states + 1) * n_actions, len(rewards)))
    rows = []
    for s in range(n_states):
        for a, outcomes in P[s].items():
            merged: dict = {}
            for p, s2, r, done in outcomes:
                if p <= 0:
                    continue
                target = n_states if done else int(s2)
                merged[target] = merged.get(target, 0.0) + float(p)
                features[s * n_actions + int(a), index[float(r)]] += float(p)
            for target, p in merged.items():
                rows.append((s, int(a), target, p))
    return np.asarray(rows, dtype=np.float64), n_states, n_actions, features, np.asarray(rewards)
