#!/usr/bin/env bash
# Accuracy on every shared data set, for this build and, side by side, a previous head's: a change
# that costs one set a quarter of its centre accuracy shows here before it lands.
#   usage: tests/bench/accuracy.sh [REV]   REV: a commit to build in a worktree and compare (optional)
# Per set: registered photos, mean rotation error, centre error (% of the ring's size) after a
# similarity alignment, sfm seconds; sceaux (intrinsics only): the principal point's distance from
# K.txt's (% of the width) and the focal length; kermit (no truth): registered photos.
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${PARALLAX_DATASETS:-$PWD/../shared/datasets}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-accuracy-bench.XXXXXX)}
REV=${1:-}
mkdir -p "$WORK"
[ -x build/app/parallax-cli ] || packaging/build.sh

json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

# poses CLI NAME IMAGES GT FORMAT: sfm from the photos, then the errors.
poses() {
  local cli=$1 name=$2 images=$3 gt=$4 format=$5 p="$WORK/$6/$2"
  rm -rf "$p"
  "$cli" run --images "$images" --project "$p" --until sfm -q > "$p.log" 2>&1 || { printf "%-14s %s\n" "$name" "failed (see $p.log)"; return; }
  local ev secs
  ev=$("$cli" eval-poses "$p" --gt "$gt" --gt-format "$format" 2>/dev/null |
    awk '/^registered/ {r=$2"/"$4} /^rotation error/ {rot=$4} /^centre RMS/ {gsub(/\(/, "", $4); c=$4} END {print r, rot, c}')
  secs=$(json "$p/project.json" "round(d['stages']['sfm']['summary']['sfm_seconds'], 1)")
  printf "%-14s %10s %10s %10s %8s\n" "$name" $ev "$secs"
}

sceaux() {
  local cli=$1 p="$WORK/$2/sceaux"
  rm -rf "$p"
  "$cli" run --images "$DATA/sceaux_castle" --project "$p" --until sfm -q > "$p.log" 2>&1 || { echo "sceaux failed"; return; }
  json "$p/project.json" "'%-14s %10s  focal %.0f px (K.txt 2906), principal point %.2f %% of the width from K.txt\'s' % ('sceaux', '%d/%d' % (d['stages']['sfm']['summary']['registered'], d['stages']['sfm']['summary']['images']), d['stages']['sfm']['summary']['cameras'][0]['params'][0], 100 * ((d['stages']['sfm']['summary']['cameras'][0]['params'][1] - 1416) ** 2 + (d['stages']['sfm']['summary']['cameras'][0]['params'][2] - 1064) ** 2) ** 0.5 / 2832)"
}

kermit() {
  local cli=$1 p="$WORK/$2/kermit"
  rm -rf "$p"
  "$cli" run --images "$DATA/bundler_kermit" --project "$p" --until sfm -q > "$p.log" 2>&1 || { echo "kermit failed"; return; }
  printf "%-14s %10s\n" kermit "$(json "$p/project.json" "'%d/%d' % (d['stages']['sfm']['summary']['registered'], d['stages']['sfm']['summary']['images'])")"
}

every_set() {  # CLI TAG LABEL
  local cli=$1 tag=$2
  mkdir -p "$WORK/$tag"
  echo
  echo "== $3"
  printf "%-14s %10s %10s %10s %8s\n" "data set" registered "rot deg" "centre %" "sfm s"
  poses "$cli" temple "$DATA/middlebury_temple_sparse_ring" "$DATA/middlebury_temple_sparse_ring/templeSR_par.txt" middlebury "$tag"
  for s in fountain-P11 Herz-Jesus-P8 Herz-Jesus-P25; do
    [ -d "$DATA/strecha_$s" ] && poses "$cli" "$s" "$DATA/strecha_$s/images" "$DATA/strecha_$s/gt_dense_cameras" strecha "$tag"
  done
  poses "$cli" robovision "$DATA/robovision_ring12/images" "$DATA/robovision_ring12/images" robovision "$tag"
  sceaux "$cli" "$tag"
  kermit "$cli" "$tag"
}

every_set "$PWD/build/app/parallax-cli" current "this build ($(git rev-parse --short HEAD)$(git diff --quiet || echo ', with uncommitted changes'))"
if [ -n "$REV" ]; then
  # Only the command-line program of the other head, through ccache (keyed relative to its tree).
  tree="$WORK/rev-tree"
  [ -d "$tree" ] || git worktree add --detach "$tree" "$REV" > /dev/null
  (cd "$tree" && export CCACHE_BASEDIR="$tree" CCACHE_NOHASHDIR=1 &&
    { [ -f build/build.ninja ] || cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release; } &&
    cmake --build build -j "$(nproc)" --target parallax-cli) > "$WORK/rev-build.log" 2>&1
  every_set "$tree/build/app/parallax-cli" rev "$REV ($(git rev-parse --short "$REV"))"
  git worktree remove --force "$tree"
fi
echo "(work folder: $WORK)"
