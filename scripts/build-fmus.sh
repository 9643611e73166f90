#!/usr/bin/env bash
# Builds the library and packages the FMUs into target/fmu.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/bootstrap.sh
cargo run --release -q -p fmu_build
