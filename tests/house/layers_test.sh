#!/usr/bin/env bash
# The layer check (cmake/check_layers.cmake) on a small tree: an allowed include passes, a deliberate
# upward include fails and names the file, the header and what the folder may use. (The real core/
# is checked at every configure.)
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/tree/low" "$tmp/tree/mid" "$tmp/tree/high"
printf '#pragma once\n' >"$tmp/tree/low/a.h"
printf '#include "low/a.h"\n#include <vector>\n' >"$tmp/tree/mid/b.h"
printf '#include "mid/b.h"\n#include "low/a.h"\n' >"$tmp/tree/high/c.cpp"
layers="low=;mid=low;high=mid"
cmake -DLAYERS_ROOT="$tmp/tree" -DLAYERS="$layers" -P "$src/cmake/check_layers.cmake" \
  || { echo "FAIL: a tree that keeps its layers was refused"; exit 1; }
printf '#pragma once\n#include "high/c.h"\n' >"$tmp/tree/low/up.h"
printf '#include "high/c.h"\n' >"$tmp/tree/mid/side.cpp"
if cmake -DLAYERS_ROOT="$tmp/tree" -DLAYERS="$layers" -P "$src/cmake/check_layers.cmake" >"$tmp/out" 2>&1; then
  echo "FAIL: low/up.h includes high/c.h and the check passed"; exit 1
fi
grep -q "tree/low/up.h includes high/c.h: low may use no other folder" "$tmp/out" \
  || { echo "FAIL: the message does not name the file and the rule:"; cat "$tmp/out"; exit 1; }
grep -q "tree/mid/side.cpp includes high/c.h: mid may use only low" "$tmp/out" \
  || { echo "FAIL: the second upward include is not named:"; cat "$tmp/out"; exit 1; }
echo "layers: the upward include was refused:"; grep "includes" "$tmp/out"
