#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, integration, real data sets), then
# the fuzz harnesses (ASan + UBSan, PARALLAX_FUZZ_SECONDS each, 40 by default) and the TSan test.
# Real-data tests read ../shared/datasets (or $PARALLAX_DATASETS); with CI=true they must run.
set -euo pipefail
cd "$(dirname "$0")/.."
packaging/install-deps.sh
packaging/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure --timeout 1800 "$@"
cd - >/dev/null
FUZZ_SEED=${FUZZ_SEED:-1} tests/fuzz/run.sh "${PARALLAX_FUZZ_SECONDS:-40}"
