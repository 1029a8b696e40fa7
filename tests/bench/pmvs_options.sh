#!/usr/bin/env bash
# The garden paper's PMVS options, each on and off (issue 10), on the robovision ring against its
# reference cloud at 640 px: points, dense seconds, precision / completeness / F at 0.5 and 1 mm.
#   seed order by straight-line distance, normal correction: the 12 given cameras;
#   sparse seeds: our own sparse model from the given intrinsics (the given cameras have no sparse
#   points), scored after a similarity that aligns our cameras to the given ones.
#   usage: tests/bench/pmvs_options.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${PARALLAX_DATASETS:-../shared/datasets}
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-pmvs-options.XXXXXX)}
mkdir -p "$WORK"
[ -x "$CLI" ] || packaging/build.sh
rv="$DATA/robovision_ring12"

measure() {  # label project eval-args... ; the remaining dense flags come from $FLAGS
  local label=$1 p=$2; shift 2
  /usr/bin/time -f "%e" -o "$WORK/t" "$CLI" dense "$p" --dense.method pmvs --dense.max_image_size 640 $FLAGS -q > "$WORK/log" 2>&1
  local pts
  pts=$(python3 -c "import json; print(json.load(open('$p/dense/summary.json'))['points'])")
  "$CLI" eval-cloud "$p" "$rv/reference/reference.ply" --tau 0.0005 0.001 "$@" --json "$WORK/e.json" > /dev/null
  python3 - "$label" "$pts" "$(cat "$WORK/t")" "$WORK/e.json" <<'PY'
import json, sys
label, pts, secs, path = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
e = json.load(open(path))
s = e["scores"]
print(f"{label:<34} {pts:>8} {secs:8.1f}   " + "   ".join(f"{x['precision']:.3f} / {x['completeness']:.3f} / {x['fscore']:.3f}" for x in s))
PY
}

printf "%-34s %8s %8s   %-25s   %-25s\n" "option" "points" "seconds" "P / C / F at 0.5 mm" "P / C / F at 1 mm"
known="$WORK/known"
rm -rf "$known"
"$CLI" import-cameras "$known" --images "$rv/images" --format robovision "$rv/images" -q > /dev/null 2>&1
FLAGS="" measure "defaults (given cameras)" "$known"
FLAGS="--dense.pmvs_seed_order distance" measure "seed order: distance" "$known"
FLAGS="--dense.pmvs_normal_correction true" measure "normal correction" "$known"
own="$WORK/own"
rm -rf "$own"
# The given intrinsics, our own poses and points (self-calibration alone finds a focal 5 times too
# short on this tiny object and registers 9 of 12).
"$CLI" import-cameras "$own" --images "$rv/images" --format robovision "$rv/images" --intrinsics-only -q > "$WORK/sfm.log" 2>&1
"$CLI" run --project "$own" --until sfm -q >> "$WORK/sfm.log" 2>&1
align=(--align sim3-from-cameras --gt "$rv/images" --gt-format robovision)
FLAGS="" measure "defaults (own sparse model)" "$own" "${align[@]}"
FLAGS="--dense.pmvs_sparse_seeds true" measure "sparse seeds (own sparse model)" "$own" "${align[@]}"
echo "(work folder: $WORK)"
