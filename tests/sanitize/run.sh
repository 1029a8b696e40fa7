#!/usr/bin/env bash
# AddressSanitizer + UndefinedBehaviorSanitizer build of the pipeline (gcc, no GUI) into build-asan/,
# and the tests CI can afford under it: the unit tests, bad input, hostile input (all but the
# address-space-limit cases, which ASan's shadow memory cannot honour) and the crash-safety tests
# (lock, stale lock, check, and 2 kills per sparse stage). Every finding fails the run.
# `tests/sanitize/run.sh all` runs every test of those suites.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${ASAN_BUILD_DIR:-build-asan}
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
if [ ! -f "$OUT/build.ninja" ]; then
  cmake -S . -B "$OUT" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPARALLAX_BUILD_GUI=OFF \
    -DCMAKE_CXX_FLAGS="$SAN" -DCMAKE_C_FLAGS="$SAN" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
fi
cmake --build "$OUT" -j "$(nproc)" --target parallax-cli unit_tests bad_input_test hostile_input_test crash_safety_test
# Leaks: libraries keep caches for the life of the process (OpenCV, Exiv2, TBB); reported but not
# fatal would hide ours among theirs, so leak checking is off and ASan's other checks are on.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
run() {
  local name=$1; shift
  local t0=$SECONDS
  if "$@" >"$OUT/$name.log" 2>&1; then echo "asan: $name clean ($((SECONDS - t0)) s)"
  else echo "asan: $name FAILED ($((SECONDS - t0)) s; log $OUT/$name.log)"; grep -E "ERROR: AddressSanitizer|runtime error|Failure|FAILED" "$OUT/$name.log" | head -20; status=1; fi
}
run unit_tests "$OUT/tests/unit_tests"
run bad_input_test "$OUT/tests/bad_input_test"
if [ "${1:-}" = all ]; then
  run hostile_input_test "$OUT/tests/hostile_input_test"
  run crash_safety_test "$OUT/tests/crash_safety_test"
else
  run hostile_input_test "$OUT/tests/hostile_input_test" --gtest_filter=-*MemoryLimit*:*HugePng*
  PARALLAX_KILL_TRIALS=2 run crash_safety_test "$OUT/tests/crash_safety_test"
fi
exit $status
