#!/usr/bin/env bash
# The strategy study's CUDA-backend rows (docs/strategies.md), in ONE device call: builds
# lfcvr with core + cuda (no io, no tests), then `lfcvr bench strategies --backend cuda`
# (GPU page tests, uploads through the device page cache, each batch waited for) under
# time budgets, a CPU-backend run on the same host for comparison, and the probability
# step at ~10^6 pages. Logs and summaries go under $OUT; a short table is printed last.
#   (here) bash scripts/gpu/prepare.sh; (device, carry .devdeps) bash scripts/gpu/device-strategies.sh
set -uo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-$PWD/out}
mkdir -p "$OUT"
deps=$PWD/.devdeps
nvidia-smi --query-gpu=name,driver_version,pcie.link.gen.current,pcie.link.width.current --format=csv >"$OUT/gpu.txt" 2>&1
t0=$(date +%s)
cmake -S . -B build-gpu -G Ninja -DCMAKE_BUILD_TYPE=Release -DLFC_WITH_IO=OFF -DLFC_WITH_VTK=OFF \
  -DLFC_WITH_QT=OFF -DLFC_WITH_CUDA=ON -DLFC_BUILD_TESTS=OFF -DCMAKE_CUDA_ARCHITECTURES=90 \
  -DLFC_GLM_INCLUDE_DIR=$deps/include -DLFC_JSON_INCLUDE_DIR=$deps/include \
  -DLFC_CLI11_INCLUDE_DIR=$deps/include >"$OUT/build.log" 2>&1 &&
  cmake --build build-gpu -j "$(nproc)" --target lfcvr >>"$OUT/build.log" 2>&1 || {
  grep -E "error" "$OUT/build.log" | head -20; echo "BUILD FAILED"; exit 1; }
echo "build: $(($(date +%s) - t0)) s"
lfcvr=build-gpu/app/lfcvr
lf=spherical:cameras=1000,width=640,page=64
s=on-demand,lru,lru-index,perspective-dr,probability
mkdir -p "$OUT/traces"
for k in orbit session jumps zoom-in; do
  $lfcvr trace generate --kind $k --aperture 1.5 --out "$OUT/traces/$k.json" >/dev/null
done
run() {  # name budget backend trace lf strategies
  if (($(date +%s) - t0 > 300)); then echo "$1: skipped (device time)"; return; fi
  timeout 60 $lfcvr bench strategies --synthetic "$5" --trace "$OUT/traces/$4.json" --budget "$2" \
    --backend "$3" --strategies "$6" --cache-size 160MB --out "$OUT/$1" >"$OUT/$1.log" 2>&1 ||
    echo "$1: FAILED (rc $?)"
  echo "$1 done at $(($(date +%s) - t0)) s"
}
for k in orbit session jumps zoom-in; do run "cuda-$k-2ms" 2ms cuda $k $lf $s; done
for k in orbit session; do run "cuda-$k-8ms" 8ms cuda $k $lf $s; done
run cpu-session-2ms 2ms cpu session $lf $s
run cuda-session-2ms-1M 2ms cuda session spherical:cameras=2430,width=640,page=32 lru,probability
rm -f "$OUT"/*/frames.csv "$OUT"/*/degradation.svg  # the device brings back a few files only
echo
for d in "$OUT"/*/; do
  [[ -f "$d/summary.md" ]] || continue
  echo "== $(basename "$d")"; grep -A8 "^| strategy | mean degradation | strategy step" "$d/summary.md" | tail -n +3
done
