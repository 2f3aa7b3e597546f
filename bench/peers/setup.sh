#!/usr/bin/env bash
# Creates bench/peers/.venv with the Python peers' packages (NumPy, SciPy, CVXPY, Clarabel).
# Optional: mmp itself never needs Python.
set -euo pipefail
cd "$(dirname "$0")"
python3 -m venv .venv
.venv/bin/pip install --quiet --upgrade pip
.venv/bin/pip install --quiet numpy scipy cvxpy clarabel
.venv/bin/python -c "import numpy, scipy, cvxpy, clarabel; print('peers ready: numpy', numpy.__version__, 'scipy', scipy.__version__, 'cvxpy', cvxpy.__version__, 'clarabel', clarabel.__version__)"
