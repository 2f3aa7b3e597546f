"""Adds each feature's complement to a grid dataset: phi' = u - phi, u the feature's largest
value over the training maps (clipped at 0 on other maps), so a nonnegative weight on "not
track" acts as a negative weight on track while every cell cost stays positive. A workaround
for hidden costs with bonus features (terrain_b's tracks) until the learners take signed
weights; see BENCHMARKS.md (DAgger section).

Usage: python bench/complement_features.py SRC DST
  SRC holds train/manifest.json and test/manifest.json (bench/terrain_b.py's layout); DST gets
  the same with 2d features named NAME and not_NAME. Needs numpy.
"""
import json
import os
import shutil
import sys

import numpy as np


def main(src: str, dst: str) -> None:
    train = json.load(open(f"{src}/train/manifest.json"))
    u = None
    for rec in train["maps"]:
        f = np.load(f"{src}/train/{rec['features']}")
        top = f.reshape(-1, f.shape[-1]).max(0)
        u = top if u is None else np.maximum(u, top)
    for split in ("train", "test"):
        m = json.load(open(f"{src}/{split}/manifest.json"))
        os.makedirs(f"{dst}/{split}", exist_ok=True)
        m["feature_names"] = m["feature_names"] + ["not_" + n for n in m["feature_names"]]
        for rec in m["maps"]:
            f = np.load(f"{src}/{split}/{rec['features']}")
            both = np.concatenate([f, np.clip(u - f, 0, None)], axis=-1).astype(f.dtype)
            np.save(f"{dst}/{split}/{rec['features']}", both)
            for key in ("blocked", "true_cost"):
                if key in rec:
                    shutil.copy(f"{src}/{split}/{rec[key]}", f"{dst}/{split}/{rec[key]}")
        json.dump(m, open(f"{dst}/{split}/manifest.json", "w"))


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
