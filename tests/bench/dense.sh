#!/usr/bin/env bash
# Dense reconstruction benchmark, next to OpenMVS 2.3.0 measured on this kind of machine
# (../shared/anchors/openmvs-cpu.md; OpenMVS is not a Debian package, so its figures are quoted).
# Per data set: Parallax's dense stage wall time, time per view, points, peak memory.
#   fountain-P11: our own sparse model, dense at 1536 px (OpenMVS's default level 1: 1536x1024)
#   temple ring:  our own sparse model, dense at 640 px (full size, OpenMVS level 0)
#   robovision:   the 12 given cameras, dense at 640 px (OpenMVS's default level 1), F-scores too
#   Each set is densified by both methods (METHODS="patchmatch pmvs" by default) on the same sparse
#   model; the method column says which.
#   usage: tests/bench/dense.sh [fountain] [temple] [robovision]   (default: all three)
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${PARALLAX_DATASETS:-../shared/datasets}
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-dense-bench.XXXXXX)}
mkdir -p "$WORK"
SETS=("$@")
METHODS=${METHODS:-patchmatch pmvs}
[ ${#SETS[@]} -eq 0 ] && SETS=(fountain temple robovision)
[ -x "$CLI" ] || packaging/build.sh

json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

row() {  # name project seconds maxrss_kb openmvs_s openmvs_points openmvs_mb
  local name=$1 p=$2 secs=$3 kb=$4
  local pts views method
  pts=$(json "$p/dense/summary.json" "d['points']"); views=$(json "$p/dense/summary.json" "d['views']")
  method=$(json "$p/dense/summary.json" "d.get('method', 'patchmatch')")
  printf "%-14s %-10s %9.1f %9.1f %10s %9.0f | %9s %10s %9s | %6.2f\n" "$name" "$method" "$secs" \
    "$(awk -v s="$secs" -v v="$views" 'BEGIN{print s/v}')" "$pts" "$(awk -v k="$kb" 'BEGIN{print k/1024}')" \
    "$5" "$6" "$7" "$(awk -v a="$secs" -v b="$5" 'BEGIN{print a/b}')"
}

# sparse_then_dense NAME IMAGES MAX_SIZE OPENMVS_S OPENMVS_POINTS OPENMVS_MB: our own sparse model, then dense timed.
sparse_then_dense() {
  local name=$1 images=$2 size=$3 p="$WORK/$1" secs kb
  rm -rf "$p"
  "$CLI" run --images "$images" --project "$p" --until sfm -q > "$WORK/$name.sparse.log" 2>&1
  for m in $METHODS; do
    /usr/bin/time -f "%e %M" -o "$WORK/$name.t" "$CLI" dense "$p" --dense.method "$m" --dense.max_image_size "$size" -q > "$WORK/$name.$m.log" 2>&1
    read -r secs kb < "$WORK/$name.t"
    row "$name" "$p" "$secs" "$kb" "$4" "$5" "$6"
  done
}

printf "\n%-14s %-10s %9s %9s %10s %9s | %9s %10s %9s | %6s\n" "data set" "method" "dense s" "s/view" "points" "peak MB" \
  "OpenMVS s" "points" "MB" "ratio"
for ds in "${SETS[@]}"; do
  case $ds in
    fountain) sparse_then_dense fountain-P11 "$DATA/strecha_fountain-P11/images" 1536 870 2529263 1240 ;;
    temple) sparse_then_dense temple-ring "$DATA/middlebury_temple_sparse_ring" 640 61 157140 210 ;;
    robovision)
      p="$WORK/robovision"; rm -rf "$p"; rv="$DATA/robovision_ring12"
      "$CLI" import-cameras "$p" --images "$rv/images" --format robovision "$rv/images" -q > "$WORK/rv.import.log" 2>&1
      for m in $METHODS; do
        /usr/bin/time -f "%e %M" -o "$WORK/rv.t" "$CLI" dense "$p" --dense.method "$m" --dense.max_image_size 640 -q > "$WORK/rv.$m.log" 2>&1
        read -r secs kb < "$WORK/rv.t"
        row robovision "$p" "$secs" "$kb" 124 204540 231
        "$CLI" eval-cloud "$p" "$rv/reference/reference.ply" --tau 0.0005 0.001 | sed 's/^/    /'
      done
      echo "    (OpenMVS: F 0.750 at 0.5 mm, 0.781 at 1 mm)" ;;
    *) echo "unknown data set $ds (fountain, temple, robovision)" ;;
  esac
done
echo "(ratio = Parallax dense seconds / OpenMVS DensifyPointCloud seconds; work folder: $WORK)"
