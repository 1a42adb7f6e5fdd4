#!/usr/bin/env bash
# The ONE command of a before/after device call: builds an older tree (OLD_DIR, a plain
# copy, e.g. `git archive REV | tar -x -C .wt/old`, carried with the call) the way
# device-build.sh builds this one, runs this tree's full device-run.sh (build, GPU tests,
# memcheck, bench, profile), then `lfcvr bench gpu` of old and new alternately (twice
# each) on the same card, and prints a row-by-row table (the mean of each row's two runs).
#   bash scripts/gpu/device-compare.sh OLD_DIR
set -uo pipefail
cd "$(dirname "$0")/../.."
old=$(cd "$1" && pwd)
OUT=${OUT:-$PWD/out}
mkdir -p "$OUT"
ln -sfn "$PWD/.devdeps" "$old/.devdeps"
(cd "$old" && bash scripts/gpu/device-build.sh) >"$OUT/build-old.log" 2>&1 || {
  tail -20 "$OUT/build-old.log"
  echo "device-compare: OLD BUILD FAILED"
}
bash scripts/gpu/device-run.sh >"$OUT/device-run.txt" 2>&1
run_rc=$?
for i in 1 2; do
  timeout 150 "$old/build-gpu/app/lfcvr" bench gpu --json "$OUT/bench-old-$i.json" >/dev/null 2>&1
  timeout 150 ./build-gpu/app/lfcvr bench gpu --json "$OUT/bench-new-$i.json" >/dev/null 2>&1
done
# name<TAB>value per row of each JSON file (one row per line), then old/new side by side.
rows() { sed -nE 's/.*"group": "([^"]*)", "name": "([^"]*)", "value": ([^,]*), "unit": "([^"]*)".*/\1: \2 [\4]\t\3/p' "$@"; }
{
  for f in old new; do
    for i in 1 2; do rows "$OUT/bench-$f-$i.json" | sed "s/^/$f\t/"; done
  done
} | awk -F'\t' '
  { sum[$1 FS $2] += $3; cnt[$1 FS $2]++; if (!seen[$2]++) order[n++] = $2 }
  END {
    printf "%-72s %12s %12s %8s\n", "row (mean of 2 runs each)", "old", "new", "new/old"
    for (i = 0; i < n; ++i) {
      k = order[i]; o = cnt["old" FS k] ? sum["old" FS k] / cnt["old" FS k] : ""
      w = cnt["new" FS k] ? sum["new" FS k] / cnt["new" FS k] : ""
      printf "%-72s %12s %12s %8s\n", substr(k, 1, 72), o == "" ? "-" : sprintf("%.4g", o),
             w == "" ? "-" : sprintf("%.4g", w), (o == "" || w == "" || o == 0) ? "" : sprintf("%.3f", w / o)
    }
  }' >"$OUT/compare.txt"
cat "$OUT/compare.txt"
echo "== device-run.sh of this tree (rc $run_rc), its tail:"
tail -45 "$OUT/device-run.txt"
[[ $run_rc == 0 ]]
