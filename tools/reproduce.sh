#!/usr/bin/env bash
# Install pinmm into .venv and reproduce the paper's results (figures, CSV, report.md) into
# reproduce/ (or the folder given as the first argument).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# the robots extra: the UR5 of Example 3 (Pinocchio's robot collection, example-robot-data)
.venv/bin/python -m pip install -q ".[robots]"
exec .venv/bin/pinmm reproduce --out "${1:-reproduce}"
