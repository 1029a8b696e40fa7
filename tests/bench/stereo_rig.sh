#!/usr/bin/env bash
# The stereo rig on KITTI odometry 06 (51 frames, 1226x370), issue 11:
#   1. the per-step tables (points per keyframe and % accepted) at T_photo 0.2 and 0.8, beside the
#      paper's Table I;
#   2. ms per keyframe for each step at the default T_photo 0.7, best of 3 runs (target: 250 ms in all);
#   3. agreement with frames 46-50 of the cloud of frames 0-45: stereo rig, and our PatchMatch dense
#      stage on the same left photos (dataset_stereo_test's two comparison tests).
#   usage: tests/bench/stereo_rig.sh    (quiet machine; about 8 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/../.."
DATA=${PARALLAX_DATASETS:-../shared/datasets}
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
TESTS=${PARALLAX_TESTS:-build/tests}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-stereo.XXXXXX)}
mkdir -p "$WORK"
[ -x "$CLI" ] || packaging/build.sh
k="$DATA/kitti_odometry_06_stereo"
p="$WORK/kitti"
rm -rf "$p"
"$CLI" import-stereo "$p" --left "$k/image_l" --right "$k/image_r" --calib "$k/calib.txt" --poses "$k/poses.txt" -q > /dev/null

table() {  # label
  python3 - "$1" "$p/dense/summary.json" <<'PY'
import json, sys
label, path = sys.argv[1], sys.argv[2]
m = json.load(open(path))["per_keyframe_mean"]
p, a, t = m["points"], m["percent_accepted"], m["ms"]
print(f"{label:<14} disparity {p['disparity']:>7}  geometric {p['geometric']:>7} ({a['geometric']:5.2f} %)  "
      f"photometric {p['photometric']:>7} ({a['photometric']:5.2f} %)  fused {p['fused']:>6} ({a['fused']:5.2f} %)")
print(f"{'':<14} ms: stereo {t['stereo']:.1f}  normalisation {t['normalisation']:.1f}  multi-view {t['multiview']:.1f}  "
      f"outliers {t['outliers']:.1f}  voxel {t['voxel']:.1f}  total {t['total']:.1f}")
PY
}

echo "== per keyframe, mean over 51 keyframes (paper, Table I: disparity 323,420; geometric 133,334 (41.23 %);"
echo "   photometric 57,675 (17.83 %) / 9,310 (2.88 %); fusion 8,851 (2.74 %) / 1,885 (0.58 %) at T_photo 0.2 / 0.8)"
for t in 0.2 0.8; do
  "$CLI" stereo-rig "$p" --force --stereo-rig.min_photo $t -q > /dev/null
  table "T_photo $t"
done
echo "== time per keyframe at T_photo 0.7 (paper, Table II, 4-core i7: 1811.6 ms), 3 runs"
for i in 1 2 3; do
  /usr/bin/time -f "%e" -o "$WORK/t" "$CLI" stereo-rig "$p" --force --stereo-rig.min_photo 0.7 -q > /dev/null
  table "run $i ($(cat "$WORK/t") s)"
done
echo "== frames 0-45 against frames 46-50"
"$TESTS/dataset_stereo_test" --gtest_filter='KittiStereo.CloudOfFrames0To45*:DatasetStereoLong.*' 2>&1 |
  grep -E "^(frames|frame |PatchMatch|\[  )" || true
