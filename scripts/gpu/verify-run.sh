#!/usr/bin/env bash
# ON THE GPU MACHINE, when little device time is left: the shortest call that still
# verifies. Builds this tree as device-build.sh does, runs every GPU test (a line per
# binary as soon as it ends, so a call cut short still shows what ran), memcheck of the
# depth-slab tests, then — given an older tree (a plain copy, as device-compare.sh takes)
# — builds it and runs `lfcvr bench gpu --quick` of both, old then new, and prints each
# row's new/old. Usage: bash scripts/gpu/verify-run.sh [OLD_DIR]
set -uo pipefail
cd "$(dirname "$0")/../.."
source scripts/gpu/bench-rows.sh
OUT=${OUT:-$PWD/out}
mkdir -p "$OUT"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
t0=$(date +%s)
bash scripts/gpu/device-build.sh >"$OUT/build.log" 2>&1 || {
  grep -E "error" "$OUT/build.log" | head -20
  echo "verify-run: BUILD FAILED"
  exit 1
}
echo "build $(($(date +%s) - t0)) s"
rc=0
for t in build-gpu/tests/cuda/cuda_*_test; do
  timeout 120 "$t" >"$OUT/$(basename "$t").log" 2>&1
  r=$?
  [ $r = 0 ] || rc=1
  echo "$(basename "$t") rc=$r: $(grep -cE '^\[       OK \]' "$OUT/$(basename "$t").log") ok," \
    "failed: $(grep -E '^\[  FAILED  \] [A-Za-z]' "$OUT/$(basename "$t").log" | sed 's/.*\] //; s/ (.*//' | sort -u | tr '\n' ' ')"
  grep -hE "^    .*(slab|identical|bit-identical)" "$OUT/$(basename "$t").log" | head -8
done
if command -v compute-sanitizer >/dev/null; then
  for f in "cuda_ray_sampling_test:*DepthSlabs*" "cuda_page_testing_test:*DepthRangesAndSlabs*"; do
    timeout 120 compute-sanitizer --tool memcheck --error-exitcode 9 "build-gpu/tests/cuda/${f%%:*}" \
      --gtest_filter="${f#*:}" --gtest_brief=1 >"$OUT/memcheck-${f%%:*}.log" 2>&1
    r=$?
    [ $r = 0 ] || rc=1
    echo "memcheck ${f#*:} rc=$r $(grep -E 'ERROR SUMMARY' "$OUT/memcheck-${f%%:*}.log")"
  done
fi
echo "tests and memcheck $(($(date +%s) - t0)) s"
if [ -n "${1:-}" ]; then
  old=$(cd "$1" && pwd)
  ln -sfn "$PWD/.devdeps" "$old/.devdeps"
  (cd "$old" && bash scripts/gpu/device-build.sh) >"$OUT/build-old.log" 2>&1 || echo "old tree: BUILD FAILED"
  timeout 100 "$old/build-gpu/app/lfcvr" bench gpu --quick --json "$OUT/bench-old.json" >/dev/null 2>&1
  timeout 100 ./build-gpu/app/lfcvr bench gpu --quick --json "$OUT/bench-new.json" >/dev/null 2>&1
  LC_ALL=C join -t $'\t' <(bench_rows "$OUT/bench-old.json" | LC_ALL=C sort) <(bench_rows "$OUT/bench-new.json" | LC_ALL=C sort) |
    awk -F'\t' '{ printf "%-70s %11.4g %11.4g %7s\n", substr($1, 1, 70), $2, $3, ($2 > 0 ? sprintf("%.3f", $3 / $2) : "") }'
  echo "all $(($(date +%s) - t0)) s"
fi
exit $rc
