#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, integration, real data sets).
# Real-data tests read ../shared/datasets (or $PARALLAX_DATASETS); with CI=true they must run.
set -euo pipefail
cd "$(dirname "$0")/.."
packaging/install-deps.sh
packaging/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure --timeout 1800 "$@"
