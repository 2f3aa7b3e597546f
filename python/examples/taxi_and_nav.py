"""Notebook-style tour of the Python package: learn a reward on gymnasium's Taxi, then a cost
map on generated terrain, and plot the learned cost (matplotlib, optional).

    pip install "./python[test]" matplotlib
    python python/examples/taxi_and_nav.py      # writes learned_cost.png
"""

import numpy as np

import mmp

# --- 1. Taxi: demonstrations from the optimal policy, a reward learned from them ---------
import gymnasium as gym

env = gym.make("Taxi-v4") if "Taxi-v4" in gym.registry else gym.make("Taxi-v3")
table = mmp.gym.transition_table(env)  # the env's MDP as arrays: transitions, reward, …
rows, F, values = table.transitions, table.features, table.reward_values
S, A = table.n_states - 1, table.n_actions  # S: the absorbing terminal
_, expert = mmp.solve(rows, table.reward, 0.95, terminals=table.terminals)


def rollout(policy, episodes=10):
    demos, total = [], 0.0
    for k in range(episodes):
        obs, _ = env.reset(seed=k)
        demo = []
        for _ in range(200):
            a = int(policy[obs])
            demo.append((int(obs), a))
            obs, r, terminated, truncated, _ = env.step(a)
            total += r
            if terminated or truncated:
                break
        demos.append(demo)
    return demos, total / episodes


demos, expert_return = rollout(expert)
taxi = mmp.TabularDataset.from_gymnasium(env, demos, discount=0.95)
model = mmp.train(taxi)  # the bundle learner, with a certified optimality gap
_, greedy = mmp.solve(rows, model.reward(F).reshape(S + 1, A), 0.95, terminals=np.array([S]))
print(f"Taxi: expert return {expert_return:.2f}, learned greedy policy {rollout(greedy)[1]:.2f}")
weights = ", ".join(f"{v:g}: {w:.3f}" for v, w in zip(values.tolist(), model.weights.tolist()))
print(f"      reward weight per reward value ({weights})")

# --- 2. Navigation: a road-loving expert on generated terrain ----------------------------
train, held_out = mmp.generate_nav(size=96, maps=2, paths=4, test_maps=1, seed=3)
nav = mmp.train(train, select=True)  # λ by cross-validation
print(f"navigation: λ = {nav.lam}, gap {nav.report['gap']:.1e}, weights {nav.weights.round(2)}")
features = held_out.features(0)
expert_path = held_out.paths(0)[0]
path, cost = nav.plan(features, tuple(expert_path[0]), tuple(expert_path[-1]))
print(f"            planned {len(path)} cells on a held-out map (expert: {len(expert_path)})")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib is not installed: no picture)")
else:
    cost_map = nav.cost_map(features)
    fig, ax = plt.subplots(figsize=(7, 6))
    im = ax.imshow(np.log(cost_map), cmap="viridis")
    ax.plot(expert_path[:, 1], expert_path[:, 0], "w-", lw=3, label="expert")
    ax.plot(path[:, 1], path[:, 0], "m-", lw=1.5, label="planned with the learned cost")
    ax.plot(*expert_path[0][::-1], "o", color="lime", mec="k", label="start")
    ax.plot(*expert_path[-1][::-1], "s", color="red", mec="k", label="goal")
    fig.colorbar(im, ax=ax, label="log learned cost per cell (relative units)")
    ax.set_title("learned cost on a held-out map")
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig("learned_cost.png", dpi=110)
    print("wrote learned_cost.png")
