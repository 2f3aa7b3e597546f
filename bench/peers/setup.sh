#!/usr/bin/env bash
# Creates bench/peers/.venv with the Python peers' packages (NumPy, SciPy, CVXPY, Clarabel,
# edsger and pandas for its input, mdpsolver).
# and mmp's Python package (for the side-by-side graph harness `graph_roads.py`, which
# times `mmp.Graph.distances` in the same loop as the peers; needs the Rust toolchain).
# Optional: mmp itself never needs Python.
set -euo pipefail
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet --upgrade pip
.venv/bin/pip install --quiet numpy scipy cvxpy clarabel pandas edsger mdpsolver
# edsger's wheel may use instructions the host lacks (it died of SIGILL on an AVX2-only AMD
# EPYC VM, December 2026): if it cannot run, build it from source for this machine
if ! .venv/bin/python -c "import numpy as np, pandas as pd; from edsger.path import Dijkstra; Dijkstra(pd.DataFrame({'tail': [0], 'head': [1], 'weight': [1.0]}), orientation='out').run(vertex_idx=0)" >/dev/null 2>&1; then
  echo "edsger's wheel does not run here: building it from source"
  .venv/bin/pip install --quiet --no-binary edsger --force-reinstall --no-deps edsger
fi
.venv/bin/pip install --quiet ../../python
.venv/bin/python -c "import numpy, scipy, cvxpy, clarabel, edsger, mdpsolver; from importlib.metadata import version as v; print('peers ready:', ', '.join(f'{p} {v(p)}' for p in ['numpy', 'scipy', 'cvxpy', 'clarabel', 'edsger', 'mdpsolver']))"
