#!/usr/bin/env bash
# Creates bench/peers/.venv with the Python peers' packages (NumPy, SciPy, CVXPY, Clarabel,
# edsger and pandas for its input, mdpsolver).
# Optional: mmp itself never needs Python.
set -euo pipefail
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet --upgrade pip
.venv/bin/pip install --quiet numpy scipy cvxpy clarabel pandas edsger mdpsolver
.venv/bin/python -c "import numpy, scipy, cvxpy, clarabel, edsger, mdpsolver; from importlib.metadata import version as v; print('peers ready:', ', '.join(f'{p} {v(p)}' for p in ['numpy', 'scipy', 'cvxpy', 'clarabel', 'edsger', 'mdpsolver']))"
