#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test (unit, integration, real data sets), then
# the fuzz harnesses (ASan + UBSan, PARALLAX_FUZZ_SECONDS each, 25 by default) and the TSan test,
# then the AddressSanitizer + UBSan build with the subset CI affords (tests/sanitize/run.sh).
#   packaging/test.sh --sanitize   also every test under ASan + UBSan, and the stage runner under TSan
#                                  (hours on 2 cores: not for CI).
# Other arguments go to ctest. Real-data tests read ../shared/datasets (or $PARALLAX_DATASETS); with
# CI=true they must run.
set -euo pipefail
cd "$(dirname "$0")/.."
SANITIZE=ci
if [ "${1:-}" = --sanitize ]; then SANITIZE=all; shift; fi
packaging/install-deps.sh
packaging/build.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure --timeout 1800 "$@"
cd - >/dev/null
FUZZ_SEED=${FUZZ_SEED:-1} tests/fuzz/run.sh "${PARALLAX_FUZZ_SECONDS:-25}"
if [ "$SANITIZE" = all ]; then
  tests/sanitize/run.sh all
  tests/sanitize/run.sh tsan
else
  tests/sanitize/run.sh
fi
