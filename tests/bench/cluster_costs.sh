#!/usr/bin/env bash
# What each sparse stage costs as the photo count grows (issue 13's plan, packaging/cluster/README.md):
# the synthetic sample at N views (320 x 240; default 50 300 1000), each stage run on its own with
# its seconds and peak memory, the database and model sizes; then a power-law fit per stage
# (seconds = a * N^b) and its extrapolation to 10,000 and 100,000 photos, written as a table and
# as packaging/cluster/costs.svg (tests/bench/cluster_costs_plot.py).
#   usage: tests/bench/cluster_costs.sh [N ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-costs.XXXXXX)}
mkdir -p "$WORK"
[ -x "$CLI" ] || packaging/build.sh
sizes=${*:-50 300 1000}
OUT=$WORK/costs.jsonl
: > "$OUT"
for n in $sizes; do
  scene=$WORK/scene$n
  [ -d "$scene/images" ] || "$CLI" sample "$scene" --views "$n" --width 320 --height 240 -q >/dev/null
  p=$WORK/p$n
  rm -rf "$p"
  "$CLI" -q new "$p" --images "$scene/images" >/dev/null
  mem="{}"
  for st in import features match sfm; do
    /usr/bin/time -f '%M' -o "$WORK/mem" "$CLI" -q "$st" "$p" >/dev/null
    mem=$(python3 -c "import json,sys; d=json.loads(sys.argv[1]); d[sys.argv[2]]=int(open(sys.argv[3]).read().split()[-1])/1024; print(json.dumps(d))" "$mem" "$st" "$WORK/mem")
  done
  python3 - "$n" "$p" "$mem" "$scene/images" >> "$OUT" <<'PY'
import json, os, sys
n, p, mem, imgs = int(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3]), sys.argv[4]
st = json.load(open(f"{p}/project.json"))["stages"]
size = lambda d: sum(os.path.getsize(os.path.join(r, f)) for r, _, fs in os.walk(d) for f in fs) / 2**20
print(json.dumps({"views": n, "seconds": {s: st[s]["seconds"] for s in ["import", "features", "match", "sfm"]},
                  "peak_mb": mem, "pairs": st["match"]["summary"]["pairs"], "registered": st["sfm"]["summary"]["registered"],
                  "database_mb": os.path.getsize(f"{p}/database.db") / 2**20, "sparse_mb": size(f"{p}/sparse"), "images_mb": size(imgs)}))
PY
  tail -1 "$OUT"
done
python3 tests/bench/cluster_costs_plot.py "$OUT" packaging/cluster/costs.svg
