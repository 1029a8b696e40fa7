#!/usr/bin/env bash
# No function in core, ui or app longer than a screen (120 lines): split a longer one into named
# steps. The scanner is checked first on a file with one function of 121 lines and one of 120.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
awk_file="$src/tests/house/function_length.awk"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
{
  echo 'struct S {'; echo '  int member(int x) const {'; for i in $(seq 1 120); do echo '    x += 1;  // { not counted'; done; echo '    return x;'; echo '  }'; echo '};'
  echo 'int freeFunction(int x) {'; for i in $(seq 1 119); do echo '    if (x) { x = 0; }'; done; echo '}'
} >"$tmp/probe.cpp"
if out=$(awk -v LIMIT=120 -f "$awk_file" "$tmp/probe.cpp"); then echo "FAIL: a 122-line member function passed"; exit 1; fi
echo "$out" | grep -q "member is 122 lines" || { echo "FAIL: the scanner said: $out"; exit 1; }
echo "$out" | grep -q freeFunction && { echo "FAIL: a 120-line function was refused: $out"; exit 1; }
cd "$src"
files=$(find core ui app -name '*.cpp' -o -name '*.h' | sort)
awk -v LIMIT=120 -f "$awk_file" $files
echo "function length: every function in core, ui and app fits in 120 lines ($(echo "$files" | wc -l) files)"
