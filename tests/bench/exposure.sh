#!/usr/bin/env bash
# Photos as taken (issue 33): per data set and darkening factor (grey levels x GAIN, rounded to 8
# bits) or added grain (Gaussian noise, grey levels), what Parallax makes of them, side by side with
# the photos as they are, so that exposure invariance can be watched over time.
#   robovision: the ring's 12 given cameras, PatchMatch at 640 px: points, F at 0.5 and 1 mm
#   temple:     the Middlebury ring from its photos: registered photos, rotation and centre error
#   usage: tests/bench/exposure.sh [robovision] [temple]   (default: both)
#   GAINS="1 0.5 0.25 0.1" and NOISES="4" choose the variants.
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${PARALLAX_DATASETS:-../shared/datasets}
BUILD=${BUILD_DIR:-build}
CLI=${PARALLAX_CLI:-$BUILD/app/parallax-cli}
SPOIL=$BUILD/tests/spoil_photos
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-exposure-bench.XXXXXX)}
GAINS=${GAINS-1 0.5 0.25 0.1}
NOISES=${NOISES-4}
SETS=("$@")
[ ${#SETS[@]} -eq 0 ] && SETS=(robovision temple)
[ -x "$CLI" ] && [ -x "$SPOIL" ] || packaging/build.sh
mkdir -p "$WORK"

json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }
variants() { for g in $GAINS; do echo "$g 0"; done; for n in $NOISES; do echo "1 $n"; done; }

robovision() {
  local rv="$DATA/robovision_ring12"
  printf "\n%-22s %7s %7s %9s %8s %8s %7s %7s %7s\n" "robovision (640 px)" gain noise points "F 0.5mm" "F 1mm" "dark %" "flat %" "noisy %"
  while read -r g n; do
    local w="$WORK/rv_${g}_${n}"
    rm -rf "$w"
    "$SPOIL" "$rv/images" "$w/images" "$g" "$n" > /dev/null
    "$CLI" import-cameras "$w/p" --images "$w/images" --format robovision "$w/images" -q > "$w/import.log" 2>&1
    "$CLI" dense "$w/p" --dense.max_image_size 640 -q > "$w/dense.log" 2>&1
    local f
    f=$("$CLI" eval-cloud "$w/p" "$rv/reference/reference.ply" --tau 0.0005 0.001 | awk '$1 == "0.0005" {a=$4} $1 == "0.001" {b=$4} END {print a, b}')
    printf "%-22s %7s %7s %9s %8s %8s %7s %7s %7s\n" "" "$g" "$n" "$(json "$w/p/dense/summary.json" "d['points']")" $f \
      "$(json "$w/p/dense/summary.json" "d['pixels']['total']['dark']")" "$(json "$w/p/dense/summary.json" "d['pixels']['total']['flat']")" \
      "$(json "$w/p/dense/summary.json" "d['pixels']['total']['noisy']")"
  done < <(variants)
}

temple() {
  local t="$DATA/middlebury_temple_sparse_ring"
  printf "\n%-22s %7s %7s %11s %10s %10s %12s\n" "temple (sparse)" gain noise registered "rot deg" "centre %" "focal search"
  while read -r g n; do
    local w="$WORK/temple_${g}_${n}"
    rm -rf "$w"
    "$SPOIL" "$t" "$w/images" "$g" "$n" > /dev/null
    "$CLI" run --images "$w/images" --project "$w/p" --until sfm -q > "$w/run.log" 2>&1 || true
    local ev
    ev=$("$CLI" eval-poses "$w/p" --gt "$t/templeSR_par.txt" --gt-format middlebury 2>/dev/null |
      awk '/^registered/ {r=$2"/"$4} /^rotation error/ {rot=$4} /^centre RMS/ {gsub(/\(/, "", $4); c=$4} END {print r, rot, c}')
    printf "%-22s %7s %7s %11s %10s %10s %12s\n" "" "$g" "$n" $ev \
      "$(json "$w/p/project.json" "'yes' if d['stages']['sfm']['summary'].get('focal_search', {}).get('searched') else 'no'")"
  done < <(variants)
}

for s in "${SETS[@]}"; do
  case $s in
    robovision) robovision ;;
    temple) temple ;;
    *) echo "unknown data set $s (robovision, temple)" ;;
  esac
done
echo "(work folder: $WORK)"
