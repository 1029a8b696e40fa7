#!/usr/bin/env bash
# The real-data dense tests too long for CI (DatasetDenseLong.*: Strecha Herz-Jesus-P8 from our own
# sparse model through the balanced dense stage, about 3 minutes on 2 cores), with their assertions.
#   usage: tests/bench/dense_long.sh   (builds first when needed)
set -euo pipefail
cd "$(dirname "$0")/../.."
[ -x "${BUILD_DIR:-build}/tests/dataset_dense_test" ] || packaging/build.sh
exec "${BUILD_DIR:-build}/tests/dataset_dense_test" --gtest_filter='DatasetDenseLong.*'
