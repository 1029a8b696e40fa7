#!/usr/bin/env bash
# Sparse reconstruction as the collection grows (issue 12): the synthetic sample from N views
# (three rings above 100 views, 320 x 240), matched exhaustively and by retrieval, then structure
# from motion. Per run: pairs, match and sfm seconds, peak memory, registered views, and the
# cameras against the renderer's (rotation mean, centre RMS in % of the scene).
#   usage: tests/bench/sparse_scale.sh [N ...]        (default: 50 300 1000; quiet machine)
#   EXHAUSTIVE_UP_TO=N: exhaustive runs only up to N views (default 300: 1000 views is ~500,000 pairs)
#   MAPPERS="incremental global": the sfm mappers to run on the retrieval matches (default both)
set -euo pipefail
cd "$(dirname "$0")/../.."
CLI=${PARALLAX_CLI:-build/app/parallax-cli}
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-scale.XXXXXX)}
EXHAUSTIVE_UP_TO=${EXHAUSTIVE_UP_TO:-300}
MAPPERS=${MAPPERS:-incremental global}
[ -x "$CLI" ] || packaging/build.sh
sizes=${*:-50 300 1000}
printf '%-6s %-23s %8s %9s %8s %9s %11s %12s %10s\n' views "matching, mapper" pairs "match s" "sfm s" "peak MB" registered "rot mean deg" "centre %"
for n in $sizes; do
  scene="$WORK/scene$n"
  [ -d "$scene/images" ] || "$CLI" sample "$scene" --views "$n" --width 320 --height 240 -q > /dev/null
  for run in exhaustive:incremental $(for m in $MAPPERS; do echo retrieval:$m; done); do
    mode=${run%%:*}; mapper=${run#*:}
    [ "$mode" = exhaustive ] && [ "$n" -gt "$EXHAUSTIVE_UP_TO" ] && continue
    p="$WORK/p$n-$mode"
    if [ "$mapper" = incremental ]; then
      rm -rf "$p"
      /usr/bin/time -f '%M' -o "$WORK/mem" "$CLI" run --project "$p" --images "$scene/images" --until sfm -q \
        --match.mode "$mode" --sfm.mapper incremental > /dev/null
    else  # the same matches, the other mapper
      /usr/bin/time -f '%M' -o "$WORK/mem" "$CLI" sfm "$p" -q --sfm.mapper "$mapper" > /dev/null
    fi
    "$CLI" eval-poses "$p" --gt "$scene/gt" --gt-format colmap --json "$WORK/eval.json" > /dev/null
    python3 - "$n" "$mode, $mapper" "$p/project.json" "$WORK/eval.json" "$(cat "$WORK/mem")" <<'PY'
import json, sys
n, mode, proj, ev, mem = sys.argv[1], sys.argv[2], json.load(open(sys.argv[3])), json.load(open(sys.argv[4])), int(sys.argv[5])
st = proj["stages"]
m, s = st["match"], st["sfm"]
print(f"{n:<6} {mode:<23} {m['summary']['pairs']:>8} {m['seconds']:>9.1f} {s['seconds']:>8.1f} {mem / 1024:>9.0f} "
      f"{s['summary']['registered']:>5} / {n:<4} {ev['rotation_mean_deg']:>12.3f} {ev['centre_rms_percent']:>10.3f}")
PY
  done
done
