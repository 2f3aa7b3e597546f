"""Tabular datasets from arrays (gymnasium environments: test_gymnasium.py)."""

import json

import numpy as np
import pytest

import mmp
from conftest import load_json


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


def test_solve_matches_a_hand_computed_chain():
    # 0 → 1 → 2 (terminal), reward 1 per step: V(0) = 1 + γ, V(1) = 1
    t = np.array([[0, 0, 1, 1.0], [1, 0, 2, 1.0]])
    r = np.ones((3, 1))
    v, pi = mmp.solve(t, r, 0.5, terminals=np.array([2]))
    assert v.tolist() == pytest.approx([1.5, 1.0, 0.0]) and pi.tolist() == [0, 0, -1]
