"""gymnasium toy-text environments (FrozenLake, Taxi, CliffWalking…) as MDP arrays.

>>> import gymnasium as gym, mmp
>>> env = gym.make("FrozenLake-v1", is_slippery=False)
>>> table = mmp.gym.transition_table(env)
>>> values, policy = mmp.solve(table.transitions, table.reward, 0.95, terminals=table.terminals)
>>> int(policy[0]) in range(4)
True
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from . import _gym


class TransitionTable(NamedTuple):
    """An environment's MDP in the arrays :func:`mmp.solve` and
    :class:`mmp.TabularDataset` take. States are the environment's observation ids
    ``0..S-1`` plus one absorbing terminal ``S`` that every ``done`` transition enters."""

    #: ``(s, a, s', p)`` rows, equal successors merged.
    transitions: np.ndarray
    #: ``(S + 1, A)`` expected reward of each (state, action); the terminal's row is 0.
    reward: np.ndarray
    #: ``[S]``: the absorbing terminal.
    terminals: np.ndarray
    #: ``((S + 1)·A, k)`` features (row ``s·A + a``): the expected one-hot of each distinct
    #: reward value, so the true reward is ``features @ reward_values``.
    features: np.ndarray
    #: The distinct reward values, in the features' column order.
    reward_values: np.ndarray
    n_states: int
    n_actions: int


def transition_table(env: Any) -> TransitionTable:
    """Reads ``env.unwrapped.P`` (``P[s][a] = [(p, s', r, done), …]``); see
    :class:`TransitionTable`. ``n_states`` counts the terminal (``S + 1``)."""
    rows, n_states, n_actions, features, values = _gym.transition_table(env)
    reward = (features @ values).reshape(n_states + 1, n_actions)
    return TransitionTable(
        transitions=rows,
        reward=reward,
        terminals=np.array([n_states], dtype=np.int64),
        features=features,
        reward_values=values,
        n_states=n_states + 1,
        n_actions=n_actions,
    )
