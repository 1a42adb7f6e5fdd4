#!/usr/bin/env bash
# ON THE GPU MACHINE (device tool, carry .devkit and .devdata): the engine's GPU tests and
# the LFCVR loop on the GPU, with the VTK device kit (../shared/device-kit). Prints a short
# table last; logs and summaries under $OUT. Build the kit here first:
#   bash scripts/gpu/make-kit.sh (it also copies golgi to .devdata/, not committed).
set -uo pipefail
source "$(dirname "$0")/kit-env.sh"
tests=""
for t in .devkit/bin/cuda_*_test; do
  n=$(basename "$t")
  timeout 150 "$t" >"$OUT/$n.log" 2>&1
  line="$n rc=$? $(grep -E '^\[  (PASSED|FAILED) ' "$OUT/$n.log" | tr '\n' ' ')"
  echo "$line"  # now, so a call cut short still shows what ran
  tests+="$line"$'\n'
done
# TESTS_ONLY=1: the CUDA tests and nothing else (a short call).
[ "${TESTS_ONLY:-0}" = 1 ] && exit 0
frames=${FRAMES:-240}
run() {  # name seconds stack size fps extra...
  local name=$1 limit=$2 stack=$3 size=$4 fps=$5; shift 5
  timeout "$limit" lfcvr session --stack "$stack" --backend cuda --size "$size" --fps "$fps" \
    --frames "$frames" --cameras 256 --idle 50% --cache-size 4GB -q "$@" --out "$OUT/$name" \
    >"$OUT/$name.log" 2>&1 || echo "$name: FAILED $(tail -2 "$OUT/$name.log")"
}
lfcvr sample --out /tmp/s1024.tif --size 1024x1024x256 >/dev/null 2>&1 || echo "sample 1024 failed"
lfcvr sample --out /tmp/s512.tif --size 512x512x64 >/dev/null 2>&1 || echo "sample 512 failed"
run s1024_60fps 220 /tmp/s1024.tif 1280x720 60
run s512_60fps 120 /tmp/s512.tif 1280x720 60
[ -f .devdata/golgi.tif ] && run golgi_60fps 100 .devdata/golgi.tif 1280x720 60
# Depth slabs on the CUDA renderer (issue 14): two slabs of the 512 x 512 x 64 stack.
run s512_2slabs 150 /tmp/s512.tif 1280x720 60 --slabs 2
echo "GPU: $(cat "$OUT/gpu.txt")"
echo "$tests"
printf "%-12s %8s %8s %8s %7s %7s %7s %7s %7s %9s\n" run ssim min prevssim below frame_p50 cache lf+comp preview vtk_full
for d in "$OUT"/*/summary.json; do
  python3 - "$d" <<'PY'
import json, sys, os
j = json.load(open(sys.argv[1]))["summary"]
n = os.path.basename(os.path.dirname(sys.argv[1]))
print(f"{n:12s} {j['mean_ssim']:8.4f} {j['min_ssim']:8.4f} {j['mean_preview_ssim']:8.4f} "
      f"{j['frames_below_preview_by_0.01']:4d}/{j['frames_after_fallback']:<4d}"
      f"{j['median_frame_ms']:7.3f} {j['median_cache_ms']:7.3f} "
      f"{j['median_light_field_ms'] + j['median_compose_ms']:7.3f} {j['median_preview_ms']:7.3f} "
      f"{j['median_vtk_full_ms']:9.3f}")
PY
done
