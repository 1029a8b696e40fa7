#!/usr/bin/env bash
# The object alone (issue 35): the dense stage with and without the automatic region of interest,
# side by side on the sample with clutter (`parallax-cli sample --clutter`, 12 views, dense at
# 400 px), each run REPEAT times on the same sparse model: the depth maps' seconds (the least of
# the repeats), their ratio (the issue's target: at most 0.8), the points, and the share of pixels
# the region leaves out. Then the same with dense.cut_background on the sparse-texture sample
# (objects before a black backdrop, known cameras, a box set by hand).
#   usage: tests/bench/region.sh        REPEAT=3 (default) chooses the repeats
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BUILD_DIR:-build}
CLI=${PARALLAX_CLI:-$BUILD/app/parallax-cli}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-region-bench.XXXXXX)}
REPEAT=${REPEAT:-3}
[ -x "$CLI" ] || packaging/build.sh
mkdir -p "$WORK"

json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# dense PROJECT ARGS...: the least depth-map seconds of REPEAT runs made afresh, then the points and
# the pixels outside the region (%).
dense() {
  local p=$1 best=""
  shift
  for _ in $(seq "$REPEAT"); do
    rm -rf "$p/dense"  # no depth map reused
    "$CLI" dense "$p" -q "$@" > "$p.dense.log" 2>&1
    local s
    s=$(json "$p/dense/summary.json" "round(d['seconds']['depth_maps'], 2)")
    best=$(python3 -c "print($s if '$best' == '' else min($s, $best))")
  done
  echo "$best $(json "$p/dense/summary.json" "d['points']") $(json "$p/dense/summary.json" "d['pixels']['total'].get('outside', 0)")"
}

"$CLI" sample "$WORK/clutter" --views 12 --clutter > /dev/null 2>&1
"$CLI" run --images "$WORK/clutter/images" --project "$WORK/clutter_p" --until sfm -q > "$WORK/sfm.log" 2>&1
read -r t_off n_off o_off < <(dense "$WORK/clutter_p" --dense.max_image_size 400 --dense.roi off)
read -r t_on n_on o_on < <(dense "$WORK/clutter_p" --dense.max_image_size 400 --dense.roi auto)
printf "\n%-34s %12s %9s %10s\n" "sample with clutter (12 views)" "depth maps s" points "outside %"
printf "%-34s %12s %9s %10s\n" "no region" "$t_off" "$n_off" "$o_off" "automatic region" "$t_on" "$n_on" "$o_on"
printf "%-34s %12s\n" "ratio (target <= 0.8)" "$(python3 -c "print(round($t_on / $t_off, 3))")"

"$CLI" sample "$WORK/plain" --views 12 --width 400 --height 300 --scene sparse-texture > /dev/null 2>&1
"$CLI" import-cameras "$WORK/plain_p" "$WORK/plain/gt" --images "$WORK/plain/images" --format colmap -q > /dev/null 2>&1
echo '{"centre": [0, 0.125, 0.45], "size": [2.1, 2.35, 1.2], "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}' > "$WORK/plain_box.json"
read -r t_box n_box o_box < <(dense "$WORK/plain_p" --dense.roi "$WORK/plain_box.json" --dense.cut_background false)
read -r t_cut n_cut o_cut < <(dense "$WORK/plain_p" --dense.roi "$WORK/plain_box.json" --dense.cut_background true)
printf "\n%-34s %12s %9s %10s\n" "black backdrop (12 views, 400 px)" "depth maps s" points "outside %"
printf "%-34s %12s %9s %10s\n" "the box's outline" "$t_box" "$n_box" "$o_box" "cut from the background" "$t_cut" "$n_cut" "$o_cut"
echo "(work folder: $WORK)"
