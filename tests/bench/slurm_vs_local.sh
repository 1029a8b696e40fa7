#!/usr/bin/env bash
# The Slurm executor's overhead (issue 13): the synthetic sample from N views (320 x 240) run to the
# sparse model on this computer (local executor) and as job arrays on a one-node cluster started
# here (packaging/cluster/one-node.sh; root and slurm-wlm needed), side by side. Prints each
# stage's seconds, the ratio of the totals (target <= 1.3), and whether the databases agree.
# UNTIL=dense goes on to the dense cloud (its depth maps as two job arrays) and compares the clouds.
#   usage: [UNTIL=sfm|dense] tests/bench/slurm_vs_local.sh [N] [extra flags for the slurm run, e.g. --slurm.images_per_task 25]
set -euo pipefail
cd "$(dirname "$0")/../.."
CLI=$(cd "$(dirname "${PARALLAX_CLI:-build/app/parallax-cli}")" && pwd)/$(basename "${PARALLAX_CLI:-build/app/parallax-cli}")
N=${1:-300}
UNTIL=${UNTIL:-sfm}
shift || true
WORK=${BENCH_DIR:-$(mktemp -d /tmp/parallax-slurm.XXXXXX)}
[ -x "$CLI" ] || packaging/build.sh
packaging/cluster/one-node.sh start "$WORK/cluster" >/dev/null
trap 'packaging/cluster/one-node.sh stop "$WORK/cluster"' EXIT
export SLURM_CONF=$WORK/cluster/slurm.conf
scene=$WORK/scene$N
[ -d "$scene/images" ] || "$CLI" sample "$scene" --views "$N" --width 320 --height 240 -q >/dev/null
rm -rf "$WORK/local" "$WORK/slurm"
t0=$(date +%s.%N)
"$CLI" -q run --project "$WORK/local" --images "$scene/images" --until "$UNTIL" >/dev/null
t1=$(date +%s.%N)
"$CLI" -q run --project "$WORK/slurm" --images "$scene/images" --until "$UNTIL" --executor slurm --slurm.cpus 1 "$@" >/dev/null
t2=$(date +%s.%N)
python3 - "$WORK" "$t0" "$t1" "$t2" "$N" "$*" "$UNTIL" <<'PY'
import json, sqlite3, sys, hashlib, os
work, t0, t1, t2, n, extra, until = sys.argv[1], *map(float, sys.argv[2:5]), sys.argv[5], sys.argv[6], sys.argv[7]
def stages(p):
    return json.load(open(f"{work}/{p}/project.json"))["stages"]
def digest(p, table):
    db = sqlite3.connect(f"{work}/{p}/database.db")
    h = hashlib.sha1()
    for row in db.execute(f"SELECT * FROM {table} ORDER BY 1"):
        h.update(repr(row).encode())
    return h.hexdigest()
L, S = stages("local"), stages("slurm")
print(f"{n} views, slurm flags: --slurm.cpus 1 {extra}")
print(f"{'stage':<9} {'local s':>8} {'slurm s':>8} {'ratio':>6}")
for st in ["import", "features", "match", "sfm"] + (["dense"] if until == "dense" else []):
    print(f"{st:<9} {L[st]['seconds']:>8.1f} {S[st]['seconds']:>8.1f} {S[st]['seconds'] / max(L[st]['seconds'], 1e-9):>6.2f}")
for st in ["features", "match"]:  # what stays on the submitting node: the merge into database.db
    m = lambda R: R[st]["summary"].get("merge_seconds", float("nan"))
    print(f"  {st} merge {m(L):>8.1f} {m(S):>8.1f}")
wl, ws = t1 - t0, t2 - t1
print(f"{'total':<9} {wl:>8.1f} {ws:>8.1f} {ws / wl:>6.2f}   (target <= 1.3)")
same = all(digest("local", t) == digest("slurm", t) for t in ["keypoints", "descriptors", "matches", "two_view_geometries"])
print("databases identical:", same, "| registered", L["sfm"]["summary"]["registered"], "/", S["sfm"]["summary"]["registered"])
if until == "dense":
    def filehash(p):
        return hashlib.sha1(open(p, "rb").read()).hexdigest() if os.path.exists(p) else "missing"
    print("fused clouds identical:", filehash(f"{work}/local/dense/fused.ply") == filehash(f"{work}/slurm/dense/fused.ply"),
          "| points", L["dense"]["summary"]["points"], "/", S["dense"]["summary"]["points"])
PY
