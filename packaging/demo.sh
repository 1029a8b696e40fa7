#!/usr/bin/env bash
# The whole demo on a fresh Debian 12 machine: installs what is missing, builds, renders the
# built-in synthetic sample, reconstructs it and says where the model is.
set -euo pipefail
cd "$(dirname "$0")/.."
packaging/install-deps.sh
packaging/build.sh
OUT=${DEMO_DIR:-out/demo}
CLI=build/app/parallax-cli
mkdir -p "$OUT"
if [ ! -d "$OUT/sample/images" ]; then
  "$CLI" sample "$OUT/sample"
fi
"$CLI" run --images "$OUT/sample/images" --project "$OUT/project"
"$CLI" eval-poses "$OUT/project" --gt "$OUT/sample/gt" --gt-format colmap | tail -n 3
# A picture of the model, rendered offscreen (no X server needed).
env -u DISPLAY "$CLI" render "$OUT/project" --out "$OUT/sparse.png" --view iso --size 1024x768
echo
echo "Demo finished."
echo "  Sparse model (COLMAP text): $OUT/project/sparse/cameras.txt, images.txt, points3D.txt"
echo "  Coloured point cloud:       $OUT/project/sparse/sparse.ply  (open in MeshLab or Blender)"
echo "  Rendered picture:           $OUT/sparse.png"
