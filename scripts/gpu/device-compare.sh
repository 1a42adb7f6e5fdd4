#!/usr/bin/env bash
# The ONE command of a before/after device call: builds older trees (each a plain copy,
# e.g. `git archive REV | tar -x -C .wt/NAME`, carried with the call) the way
# device-build.sh builds this one, runs this tree's full device-run.sh (build, GPU tests,
# memcheck, bench, profile), then `lfcvr bench gpu` of every tree in turn, twice, on the
# same card, and prints a row-by-row table (the mean of each row's two runs).
#   bash scripts/gpu/device-compare.sh OLD_DIR [OLD_DIR...]
set -uo pipefail
cd "$(dirname "$0")/../.."
source scripts/gpu/bench-rows.sh
OUT=${OUT:-$PWD/out}
mkdir -p "$OUT"
olds=()
for d in "$@"; do
  d=$(cd "$d" && pwd)
  olds+=("$d")
  ln -sfn "$PWD/.devdeps" "$d/.devdeps"
  (cd "$d" && bash scripts/gpu/device-build.sh) >"$OUT/build-$(basename "$d").log" 2>&1 || {
    tail -20 "$OUT/build-$(basename "$d").log"
    echo "device-compare: BUILD FAILED in $d"
  }
done
bash scripts/gpu/device-run.sh >"$OUT/device-run.txt" 2>&1
run_rc=$?
names=()
for d in "${olds[@]}"; do names+=("$(basename "$d")"); done
names+=(new)
for i in 1 2; do
  for n in "${names[@]}"; do
    exe=./build-gpu/app/lfcvr
    for d in "${olds[@]}"; do [[ $(basename "$d") == "$n" ]] && exe="$d/build-gpu/app/lfcvr"; done
    timeout 150 "$exe" bench gpu --json "$OUT/bench-$n-$i.json" >/dev/null 2>&1
  done
done
# "tree<TAB>group: name [unit]<TAB>value" per row of each JSON file (one row per line).
for n in "${names[@]}"; do
  for i in 1 2; do [[ -f "$OUT/bench-$n-$i.json" ]] && bench_rows "$OUT/bench-$n-$i.json" | sed "s/^/$n\t/"; done
done | awk -F'\t' -v trees="${names[*]}" '
  BEGIN { nt = split(trees, t, " ") }
  { sum[$1 FS $2] += $3; cnt[$1 FS $2]++; if (!seen[$2]++) order[n++] = $2 }
  END {
    printf "%-66s", "row (mean of 2 runs)"
    for (j = 1; j <= nt; ++j) printf " %11s", t[j]
    printf " %9s %9s\n", "new/" t[1], (nt > 2 ? "new/" t[nt - 1] : "")
    for (i = 0; i < n; ++i) {
      k = order[i]; printf "%-66s", substr(k, 1, 66)
      for (j = 1; j <= nt; ++j) {
        c = cnt[t[j] FS k]; v[j] = c ? sum[t[j] FS k] / c : ""
        printf " %11s", c ? sprintf("%.4g", v[j]) : "-"
      }
      r1 = (v[1] == "" || v[nt] == "" || v[1] == 0) ? "" : sprintf("%.3f", v[nt] / v[1])
      r2 = (nt < 3 || v[nt - 1] == "" || v[nt] == "" || v[nt - 1] == 0) ? "" : sprintf("%.3f", v[nt] / v[nt - 1])
      printf " %9s %9s\n", r1, r2
    }
  }' >"$OUT/compare.txt"
cat "$OUT/compare.txt"
echo "== device-run.sh of this tree (rc $run_rc), its tail:"
tail -45 "$OUT/device-run.txt"
[[ $run_rc == 0 ]]
