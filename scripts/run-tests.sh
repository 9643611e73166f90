#!/usr/bin/env bash
# The whole test suite: Rust unit and integration tests, then the FMUs built and tested
# through fmpy and libcosim the way users drive them.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build-fmus.sh
# Release, so the tests reuse the build fmu_build just made.
cargo test --release --workspace -q
.venv/bin/python -m pytest -q tests/python "$@"
