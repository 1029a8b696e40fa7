#!/usr/bin/env bash
# The real-data dense tests too long for CI (DatasetDenseLong.*: Strecha fountain-P11 from photos to
# a textured model, and Herz-Jesus-P8 from our own sparse model through the balanced dense stage;
# about 8 minutes together on a fast 2-core machine), with their assertions.
#   usage: tests/bench/dense_long.sh   (builds first when needed)
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -x "${BUILD_DIR:-build}/tests/dataset_dense_test" ] || packaging/build.sh
exec "${BUILD_DIR:-build}/tests/dataset_dense_test" --gtest_filter='DatasetDenseLong.*'
