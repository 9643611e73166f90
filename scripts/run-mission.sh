#!/usr/bin/env bash
# Builds the FMUs and runs the default scenario through fmpy, writing CSV and plots to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-fmus.sh
PYTHONPATH=python .venv/bin/python -m quadsim.demo --out out "$@"
