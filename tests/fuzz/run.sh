#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, ASan + UBSan) and the TSan thread test into build-fuzz/,
# replays every input that once crashed (tests/fuzz/regressions/HARNESS/), fuzzes each loader for
# SECONDS (default 300; CI passes 25), and runs the TSan test. FUZZ_SEED fixes libFuzzer's
# seed (packaging/test.sh uses 1, so that CI explores the same inputs every time; 0 = random). Exit 1 on any finding; a new
# crashing input is left in build-fuzz/findings/HARNESS/ (copy it into regressions/ with the fix).
# Seeds come from the built-in sample (needs build/app/parallax-cli) and the data sets' small files.
# FUZZ_HARNESSES="fuzz_ply fuzz_database" limits the run to those harnesses.
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS_EACH=${1:-300}
OUT=${FUZZ_BUILD_DIR:-build-fuzz}
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-1}
CLI=${BUILD_DIR:-build}/app/parallax-cli
DATA=${PARALLAX_DATASETS:-$(cd .. && pwd)/shared/datasets}
HARNESSES=${FUZZ_HARNESSES:-"fuzz_project_json fuzz_colmap_text fuzz_ply fuzz_known_cameras fuzz_database fuzz_image"}

if [ ! -f "$OUT/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S tests/fuzz -B "$OUT" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
fi
cmake --build "$OUT" -j "$(nproc)"

# Seed corpora: real files of each kind.
SEEDS="$OUT/seeds"
if [ ! -d "$SEEDS/fuzz_image" ]; then
  rm -rf "$SEEDS" "$OUT/sample"
  for h in fuzz_project_json fuzz_colmap_text fuzz_ply fuzz_known_cameras fuzz_database fuzz_image; do mkdir -p "$SEEDS/$h"; done
  "$CLI" -q sample "$OUT/sample/tiny" --views 3 --width 64 --height 64 >/dev/null
  "$CLI" -q sample "$OUT/sample/scene" --views 12 >/dev/null
  "$CLI" -q run --project "$OUT/sample/project" --images "$OUT/sample/scene/images" --until sfm >/dev/null
  P="$OUT/sample/project"
  cp "$P/project.json" "$SEEDS/fuzz_project_json/"
  head -c 20000 "$P/sparse/points3D.txt" > "$OUT/p3d"
  { cat "$P/sparse/cameras.txt"; printf '\n====\n'; head -n 12 "$P/sparse/images.txt"; printf '\n====\n'; head -n 20 "$P/sparse/points3D.txt"; } \
    > "$SEEDS/fuzz_colmap_text/sample"
  head -c 60000 "$P/sparse/sparse.ply" > "$SEEDS/fuzz_ply/sparse_head.ply"
  printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n' \
    > "$SEEDS/fuzz_ply/triangle.ply"
  cp "$P/database.db" "$SEEDS/fuzz_database/"
  cp "$OUT"/sample/tiny/images/*.png "$SEEDS/fuzz_image/"
  [ -f "$DATA/bundler_kermit/kermit010.jpg" ] && cp "$DATA/bundler_kermit/kermit010.jpg" "$SEEDS/fuzz_image/"
  # PGM (text and binary) and a little TIFF: the other formats the image codec reads.
  printf 'P2\n# grey\n3 2\n255\n0 128 255\n64 32 16\n' > "$SEEDS/fuzz_image/text.pgm"
  printf 'P6\n2 2\n255\n\377\0\0\0\377\0\0\0\377\200\200\200' > "$SEEDS/fuzz_image/colour.ppm"
  python3 - "$SEEDS/fuzz_image/grey.tif" <<'PY'
import struct, sys
w, h = 8, 4
pixels = bytes((x * 32 + y * 8) % 256 for y in range(h) for x in range(w))
tags = [(256, 3, 1, w), (257, 3, 1, h), (258, 3, 1, 8), (259, 3, 1, 1), (262, 3, 1, 1), (273, 4, 1, 8),
        (277, 3, 1, 1), (278, 3, 1, h), (279, 4, 1, len(pixels))]
ifd = 8 + len(pixels)
out = b"II*\0" + struct.pack("<I", ifd) + pixels + struct.pack("<H", len(tags))
for tag, kind, count, value in tags:
    out += struct.pack("<HHI", tag, kind, count) + (struct.pack("<HH", value, 0) if kind == 3 else struct.pack("<I", value))
open(sys.argv[1], "wb").write(out + struct.pack("<I", 0))
PY
  if [ -f "$DATA/middlebury_temple_sparse_ring/templeSR_par.txt" ]; then
    { printf '\x00'; head -n 4 "$DATA/middlebury_temple_sparse_ring/templeSR_par.txt"; } > "$SEEDS/fuzz_known_cameras/middlebury"
  fi
  if [ -f "$DATA/strecha_fountain-P11/gt_dense_cameras/0000.jpg.camera" ]; then
    { printf '\x01'; cat "$DATA/strecha_fountain-P11/gt_dense_cameras/0000.jpg.camera"; } > "$SEEDS/fuzz_known_cameras/strecha"
  fi
  R="$DATA/robovision_ring12/images"
  if [ -f "$R/intrinsics_camera01.txt" ]; then
    { printf '\x02'; grep -v '^#' "$R/intrinsics_camera01.txt" | grep -v '^$'; printf '\n====\n'; cat "$R/extrinsics_camera01.txt"; } \
      > "$SEEDS/fuzz_known_cameras/robovision"
  fi
  K="$DATA/kitti_odometry_06_stereo"
  if [ -f "$K/calib.txt" ]; then
    { printf '\x04'; cat "$K/calib.txt"; printf '\n====\n'; head -n 3 "$K/poses.txt"; } > "$SEEDS/fuzz_known_cameras/kitti"
  fi
  printf '\x03{"a.png": {"model": "PINHOLE", "width": 640, "height": 480, "params": [500, 500, 320, 240]}}' \
    > "$SEEDS/fuzz_known_cameras/intrinsics"
fi

# The harnesses write each input to a scratch folder under the temporary directory: keep those in
# one folder of the build, removed when the run ends (crashed harnesses cannot clean up after themselves).
case "$OUT" in /*) TMPDIR="$OUT/tmp" ;; *) TMPDIR="$PWD/$OUT/tmp" ;; esac
export TMPDIR
rm -rf "$TMPDIR" && mkdir -p "$TMPDIR"
trap 'rm -rf "$TMPDIR"' EXIT

status=0
# Every input that once crashed must now pass.
for h in $HARNESSES; do
  if [ -d "tests/fuzz/regressions/$h" ] && [ -n "$(ls -A "tests/fuzz/regressions/$h")" ]; then
    if ! "$OUT/$h" "tests/fuzz/regressions/$h"/* >"$OUT/$h.regressions.log" 2>&1; then
      echo "fuzz: $h fails on a regression input again (see $OUT/$h.regressions.log)"
      status=1
    fi
  fi
done

# Fuzz two at a time (two cores).
fuzz_one() {
  local h=$1
  mkdir -p "$OUT/corpus/$h" "$OUT/findings/$h"
  "$OUT/$h" "$OUT/corpus/$h" "$SEEDS/$h" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
    -seed="${FUZZ_SEED:-0}" -print_final_stats=1 -artifact_prefix="$OUT/findings/$h/" >"$OUT/$h.log" 2>&1
}
set -- $HARNESSES
while [ $# -gt 0 ]; do
  pids=()
  for h in "$1" "${2:-}"; do
    [ -n "$h" ] || continue
    fuzz_one "$h" & pids+=("$!:$h")
  done
  for p in "${pids[@]}"; do
    pid=${p%%:*}; h=${p#*:}
    if wait "$pid"; then r=ok; else r=FOUND; status=1; fi
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$OUT/$h.log" | grep -o '[0-9]*$' || echo 0)
    cov=$(grep -o 'cov: [0-9]*' "$OUT/$h.log" | tail -1 | grep -o '[0-9]*' || echo 0)
    echo "fuzz: $h $r: $execs executions in ${SECONDS_EACH} s, coverage $cov edges$( [ "$r" = FOUND ] && echo "; input in $OUT/findings/$h/, log $OUT/$h.log")"
    if [ "$r" = FOUND ]; then
      # CI keeps only what is printed: the sanitizer's report and the input itself (base64), so that
      # a finding on another machine can be replayed here: base64 -d > input && $OUT/$h input
      grep -E -A 25 '^==[0-9]+==(ERROR|WARNING)|runtime error|ALARM|out-of-memory|deadly signal' "$OUT/$h.log" | head -60 || true
      for f in "$OUT/findings/$h"/*; do
        [ -f "$f" ] || continue
        echo "fuzz: input $(basename "$f") ($(stat -c %s "$f") bytes), base64:"
        head -c 8192 "$f" | base64 -w 100
      done
    fi
  done
  shift 2 2>/dev/null || shift $#
done

if TSAN_OPTIONS="suppressions=$PWD/tests/fuzz/tsan.supp exitcode=66" "$OUT/tsan_threads" >"$OUT/tsan.log" 2>&1; then
  echo "tsan: thread pool, progress and cancellation: clean"
else
  echo "tsan: FOUND a problem (see $OUT/tsan.log)"; tail -30 "$OUT/tsan.log"; status=1
fi
exit $status
