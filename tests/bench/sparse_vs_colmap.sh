#!/usr/bin/env bash
# Side-by-side sparse reconstruction: COLMAP 3.8 (CPU) and Parallax on the same folders, one after
# the other on the same machine. Prints per data set both wall times, the ratio, registered images
# and peak memory. Installs colmap from Debian when missing.
#   usage: tests/bench/sparse_vs_colmap.sh [dataset ...]   (default: sceaux_castle middlebury_temple_sparse_ring)
#   BENCH_ROUNDS=N (default 1): N rounds per data set, COLMAP then Parallax in each; prints every
#   round and the median ratio (this virtual machine's speed drifts by up to 30 % within an hour:
#   one round's ratio moves by about 0.03). Each round also prints "chase ns", a probe of the
#   machine's state taken just after it (tests/bench/chase_probe.cpp): 17 - 20 ns in a normal
#   hour of this project's VM; a chase of the same kind read 29 - 51 ns in its slow spells, where
#   the temple's ratio rises.
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${PARALLAX_DATASETS:-../shared/datasets}
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-bench.XXXXXX)}
SETS=("$@")
[ ${#SETS[@]} -eq 0 ] && SETS=(sceaux_castle middlebury_temple_sparse_ring)

if ! command -v colmap >/dev/null; then
  echo "installing colmap (Debian package)"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends colmap
fi
[ -x "$CLI" ] || packaging/build.sh
export QT_QPA_PLATFORM=offscreen

# timed LABEL CMD...: runs CMD under /usr/bin/time, appends "seconds maxrss_kb" to $WORK/LABEL.time
timed() {
  local label=$1; shift
  /usr/bin/time -f "%e %M" -o "$WORK/$label.t" "$@" > "$WORK/$label.log" 2>&1 || { echo "FAILED: $*  (see $WORK/$label.log)"; return 1; }
  cat "$WORK/$label.t" >> "$WORK/$label.time"
}
# (two decimals: the temple's run is about 1.8 s, and rounding it to 0.1 s moved its ratio by up to 0.005)
sum_time() { awk '{s+=$1} END {printf "%.2f", s}' "$1"; }
max_mem() { awk '{if ($2>m) m=$2} END {printf "%.0f", m/1024}' "$1"; }

# The machine's state after each round ("chase ns", tests/bench/chase_probe.cpp; "-" without a C++
# compiler): where it is well above 20 ns the virtual machine is in a slow spell.
PROBE="$WORK/chase_probe"
c++ -O2 -o "$PROBE" tests/bench/chase_probe.cpp 2>/dev/null || PROBE=""
chase_ns() { if [ -n "$PROBE" ]; then "$PROBE" || echo "-"; else echo "-"; fi; }

ROUNDS=${BENCH_ROUNDS:-1}
printf "\n%-32s %10s %10s %7s %12s %12s %10s %10s %8s\n" "data set" "COLMAP s" "Parallax s" "ratio" "COLMAP reg" "Parallax reg" "COLMAP MB" "Parallax MB" "chase ns"
for ds in "${SETS[@]}"; do
  img="$DATA/$ds"; [ -d "$img/images" ] && img="$img/images"
  [ -d "$img" ] || { echo "$ds: not found under $DATA"; continue; }
  n=$(find "$img" -maxdepth 1 -type f \( -iname '*.jpg' -o -iname '*.png' -o -iname '*.jpeg' \) | wc -l)
  ratios=()
  for round in $(seq 1 "$ROUNDS"); do
    c="$WORK/colmap_$ds"; p="$WORK/parallax_$ds"
    rm -rf "$c" "$p" "$WORK/colmap_$ds.time" "$WORK/parallax_$ds.time"; mkdir -p "$c/sparse"
    timed "colmap_$ds" colmap feature_extractor --database_path "$c/db.db" --image_path "$img" \
        --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0
    timed "colmap_$ds" colmap exhaustive_matcher --database_path "$c/db.db" --SiftMatching.use_gpu 0
    timed "colmap_$ds" colmap mapper --database_path "$c/db.db" --image_path "$img" --output_path "$c/sparse"
    creg=0
    if [ -d "$c/sparse/0" ]; then
      colmap model_converter --input_path "$c/sparse/0" --output_path "$c/sparse/0" --output_type TXT >/dev/null 2>&1
      creg=$(grep -v '^#' "$c/sparse/0/images.txt" | awk 'NF>0' | awk 'NR%2==1' | wc -l)
    fi
    timed "parallax_$ds" "$CLI" run --images "$img" --project "$p" --until sfm
    preg=$(python3 -c "import json;print(json.load(open('$p/sparse/summary.json'))['registered'])")
    ct=$(sum_time "$WORK/colmap_$ds.time"); pt=$(sum_time "$WORK/parallax_$ds.time")
    ratio=$(awk -v a="$pt" -v b="$ct" 'BEGIN {printf "%.3f", a/b}')
    printf "%-32s %10s %10s %7s %12s %12s %10s %10s %8s\n" "$ds" "$ct" "$pt" "$ratio" "$creg/$n" "$preg/$n" \
        "$(max_mem "$WORK/colmap_$ds.time")" "$(max_mem "$WORK/parallax_$ds.time")" "$(chase_ns)"
    ratios+=("$ratio")
  done
  if [ "$ROUNDS" -gt 1 ]; then
    echo "    median ratio of $ROUNDS rounds: $(printf '%s\n' "${ratios[@]}" | sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}')"
  fi
  # COLMAP's mapper on Parallax's own database: the database is COLMAP-readable.
  mkdir -p "$p/colmap_check"
  # (COLMAP's default initial pair needs 100 inliers and 16 deg; small photo sets have fewer.)
  if colmap mapper --database_path "$p/database.db" --image_path "$img" --output_path "$p/colmap_check" \
       --Mapper.init_min_num_inliers 30 --Mapper.init_min_tri_angle 8 --Mapper.min_model_size 3 > "$WORK/check_$ds.log" 2>&1 \
     && [ -d "$p/colmap_check/0" ]; then
    echo "    colmap mapper read Parallax's database.db: ok"
  else
    echo "    colmap mapper on Parallax's database.db FAILED (see $WORK/check_$ds.log)"
  fi
done
echo "(work folder: $WORK)"
