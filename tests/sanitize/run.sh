#!/usr/bin/env bash
# Sanitizer builds of the pipeline (gcc, no GUI) and the tests they run. Every finding fails the run.
#   tests/sanitize/run.sh        AddressSanitizer + UndefinedBehaviorSanitizer into build-asan/, and
#                                the subset CI affords: the unit tests, bad input, and the sample's
#                                sparse run with the hostile project files, databases, links, full
#                                disk and read-only folder, the kill harness on the sparse stages
#                                (4 kills each instead of 20: about 2 minutes), the stereo rig on
#                                the Middlebury and KITTI frames (2 minutes), and three real photo
#                                sets to their sparse models (temple PNGs, kermit and Herz-Jesu
#                                JPEGs: 70 s).
#   tests/sanitize/run.sh all    the same build, every test of it (ctest: the whole suite but the
#                                GUI's; the data-set tests take hours under ASan on 2 cores).
#   tests/sanitize/run.sh tsan   ThreadSanitizer into build-tsan/: the thread pool and the stage
#                                runner with cancellation (the unit tests, the sample's sparse run
#                                with a cancel in each stage, one dense run on the thread pool):
#                                about 50 minutes on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/../.."
MODE=${1:-ci}
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
if [ "$MODE" = tsan ]; then
  OUT=${TSAN_BUILD_DIR:-build-tsan}
  SAN="-fsanitize=thread -fno-omit-frame-pointer"
else
  OUT=${ASAN_BUILD_DIR:-build-asan}
  SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
fi
if [ ! -f "$OUT/build.ninja" ]; then
  # -O1 -g1 (line tables only): the sanitizers' usual level, and far cheaper to compile than -O2 -g.
  cmake -S . -B "$OUT" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DCMAKE_C_FLAGS_DEBUG="-O1 -g1" \
    -DPARALLAX_BUILD_GUI=OFF -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" -DCMAKE_EXE_LINKER_FLAGS="${SAN%% -fno-sanitize-recover*}" >/dev/null
fi
t0=$SECONDS
case $MODE in
  ci) cmake --build "$OUT" -j "$(nproc)" --target parallax-cli unit_tests bad_input_test hostile_input_test crash_safety_test dataset_sparse_test \
        dataset_stereo_test ;;
  tsan) cmake --build "$OUT" -j "$(nproc)" --target parallax-cli unit_tests sample_sfm_test dense_test ;;
  all) cmake --build "$OUT" -j "$(nproc)" ;;
  *) echo "usage: $0 [all|tsan]" >&2; exit 2 ;;
esac
echo "sanitize: $OUT built in $((SECONDS - t0)) s"
# Leaks: libraries keep caches for the life of the process (OpenCV, Exiv2, TBB); reported but not
# fatal would hide ours among theirs, so leak checking is off and ASan's other checks are on.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# The libraries are not built with TSan: what races inside them cannot be told from what does not.
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$PWD/tests/fuzz/tsan.supp"
status=0
run() {
  local name=$1; shift
  local t=$SECONDS
  if "$@" >"$OUT/$name.log" 2>&1; then echo "sanitize: $name clean ($((SECONDS - t)) s)"
  else
    echo "sanitize: $name FAILED ($((SECONDS - t)) s; log $OUT/$name.log)"
    grep -E "ERROR: AddressSanitizer|WARNING: ThreadSanitizer|runtime error|Failure|FAILED" "$OUT/$name.log" | head -20
    status=1
  fi
}
case $MODE in
  ci)
    # What fits CI's time (about 9 minutes on 2 cores): a reconstruction under ASan takes 5 to 10
    # times as long, PatchMatch 24 times (dense_test: 25 minutes); the dense stages' tests and the
    # rest of the data sets run in `all`.
    run unit_tests "$OUT/tests/unit_tests"
    run bad_input_test "$OUT/tests/bad_input_test" --gtest_filter=-*BrokenFiles*
    run hostile_input_test "$OUT/tests/hostile_input_test" \
      --gtest_filter=*ProjectFile*:*DatabaseFrom*:*SymbolicLinks*:*FullDisk*:*ReadOnly*
    # The sparse stages killed at random moments and run again (the kill harness, its files'
    # recovery and the project lock), under ASan: 2 kills a stage took 103 s. The later stages'
    # harness runs in `all` (measured clean 2026-12-19, 2 kills each: dense 343 s, mesh, holes,
    # texture and export 41 s after their reference project, about 2 minutes more: CI's 45
    # minutes do not hold it).
    PARALLAX_KILL_TRIALS=4 run crash_safety_test "$OUT/tests/crash_safety_test" \
      --gtest_filter=*Import*:*Features*:*Match*:*Sfm*:*OneWriter*:*StaleLock*:*CheckFinds*
    run dataset_sparse_test "$OUT/tests/dataset_sparse_test" --gtest_filter=*TempleSparseRing:*Kermit*:*HerzJesus*
    # The stereo rig on real frames (Middlebury, KITTI's 51 frames through the CLI: about 2 minutes
    # under ASan); it found a read past the last row in the fusion's photometric check
    # (stereo_fusion.cpp, 2026-12-19). The other KITTI tests run in `all` (clean, 70 s more).
    run dataset_stereo_test "$OUT/tests/dataset_stereo_test" --gtest_filter=MiddleburyStereo.*:KittiStereo.StageOn*:KittiStereo.Bad* ;;
  tsan)
    run unit_tests "$OUT/tests/unit_tests"
    # The cancel test runs the whole sparse pipeline on the pool, then cancels features, match and
    # sfm mid-stage (10 min under TSan); the dense run is another 35 min.
    run sample_sfm_test "$OUT/tests/sample_sfm_test" --gtest_filter=*Cancelled*
    run dense_test "$OUT/tests/dense_test" --gtest_filter=SampleDense.KnownCamerasCloudMatchesTheTrueSurface ;;
  all)
    run ctest ctest --test-dir "$OUT" --output-on-failure --timeout 20000 ;;
esac
exit $status
