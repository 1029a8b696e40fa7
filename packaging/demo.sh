#!/usr/bin/env bash
# The whole demo on a fresh Debian 12 machine: installs what is missing, builds, renders the
# built-in synthetic sample, reconstructs it (sparse, dense, mesh, holes, texture, export) and says
# where the models are.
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
# Pictures of the models, rendered offscreen (no X server needed).
env -u DISPLAY "$CLI" render "$OUT/project/sparse" --out "$OUT/sparse.png" --view iso --size 1024x768
env -u DISPLAY "$CLI" render "$OUT/project/dense/fused.ply" --out "$OUT/dense.png" --view iso --size 1024x768 --point-size 1
env -u DISPLAY "$CLI" render "$OUT/project" --mode textured --out "$OUT/model.png" --view iso --size 1024x768
echo
echo "Demo finished."
echo "  Sparse model (COLMAP text): $OUT/project/sparse/cameras.txt, images.txt, points3D.txt"
echo "  Coloured point cloud:       $OUT/project/sparse/sparse.ply  (open in MeshLab or Blender)"
echo "  Dense cloud:                $OUT/project/dense/fused.ply  (points with normals and colours)"
echo "  Textured model:             $OUT/project/export/model.obj (+ model.mtl, texture_0.png) and model.glb"
echo "                              (MeshLab: model.ply; Blender: model.glb or model.obj)"
echo "  Rendered pictures:          $OUT/sparse.png, $OUT/dense.png, $OUT/model.png"
