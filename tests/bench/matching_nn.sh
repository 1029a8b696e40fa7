#!/usr/bin/env bash
# Exact against approximate nearest neighbours in the match stage (issue 12), as the feature count
# per photo grows: where `match.nearest_neighbours = auto` should switch. Four photos of the sceaux
# castle at full size (six pairs), features kept up to N per photo; for each N the match stage runs
# with the exact search (the 8-bit VNNI kernel where the CPU has it, and the float GEMM that other
# CPUs take, PARALLAX_FLOAT_MATCHING=1) and with FLANN's kd-trees. Prints the stage's wall time (both
# cores) and what survives geometric verification: the approximate search's loss in matches.
#   usage: tests/bench/matching_nn.sh [N ...]     (default: 8000 16000 24000 40000; quiet machine)
#   PHOTOS=K: the first K photos (default 4)
set -euo pipefail
cd "$(dirname "$0")/../.."
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
DATA=${PARALLAX_DATASETS:-../shared/datasets}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-nn.XXXXXX)}
PHOTOS=${PHOTOS:-4}
[ -x "$CLI" ] || packaging/build.sh
src="$DATA/sceaux_castle"
[ -d "$src" ] || { echo "matching_nn: $src not found (PARALLAX_DATASETS)" >&2; exit 1; }
mkdir -p "$WORK/images"
for f in $(ls "$src" | grep -i '\.jpg$' | head -n "$PHOTOS"); do ln -sf "$(cd "$src" && pwd)/$f" "$WORK/images/$f"; done
vnni=$(grep -q avx512_vnni /proc/cpuinfo && echo yes || echo no)
sizes=${*:-8000 16000 24000 40000}
printf '%-9s %-13s %-12s %8s %15s %16s\n' features "exact kernel" search "match s" "verified pairs" "verified matches"
for n in $sizes; do
  p="$WORK/p$n"
  [ -f "$p/database.db" ] || "$CLI" run --images "$WORK/images" --project "$p" --until features -q \
    --features.max_features "$n" --features.max_image_size 3000 > /dev/null
  for kernel in vnni float; do
    [ "$kernel" = vnni ] && [ "$vnni" = no ] && continue
    for search in exact approximate; do
      [ "$kernel" = float ] && [ "$search" = approximate ] && [ "$vnni" = yes ] && continue  # the same trees either way
      if [ "$kernel" = float ]; then export PARALLAX_FLOAT_MATCHING=1; else unset PARALLAX_FLOAT_MATCHING; fi
      "$CLI" match "$p" --force -q --match.nearest_neighbours "$search" > /dev/null
      python3 - "$n" "$kernel" "$search" "$p/project.json" <<'PY'
import json, sys
n, kernel, search, proj = sys.argv[1], sys.argv[2], sys.argv[3], json.load(open(sys.argv[4]))
st = proj["stages"]
m, f = st["match"], st["features"]["summary"]
print(f"{round(f['features_per_image']):<9} {kernel if search == 'exact' else '-':<13} {search:<12} {m['seconds']:>8.2f} "
      f"{m['summary']['verified_pairs']:>8} / {m['summary']['pairs']:<5} {m['summary']['verified_matches']:>16}")
PY
    done
  done
done
unset PARALLAX_FLOAT_MATCHING
echo "(work folder: $WORK)"
