#!/usr/bin/env bash
# ON THE GPU MACHINE (device tool, carry .devkit; kit from LEAN=1 scripts/gpu/make-kit.sh):
# depth-aware sampling on the card (issue 14). The CUDA ray-sampling tests (depth-aware
# frames bit-identical to the CPU), then `lfcvr session --backend cuda` at 1280x720,
# 60 fps, with and without depth layers on golgi-like and thick stacks: the light-field
# ms per frame (depth costs lookups) and SSIM against full resolution. Table last.
set -uo pipefail
source "$(dirname "$0")/kit-env.sh"
for t in cuda_ray_sampling_test cuda_page_testing_test cuda_compositor_test cuda_engine_backend_test; do
  timeout 120 "$t" >"$OUT/$t.log" 2>&1
  echo "$t rc=$? $(grep -E '^\[  (PASSED|FAILED) |depth-aware' "$OUT/$t.log" | tr '\n' ' ')"
done
lfcvr sample --out /tmp/s512.tif --size 512x512x64 >/dev/null 2>&1 || echo "sample 512 failed"
lfcvr sample --out /tmp/s256.tif --size 256x256x48 >/dev/null 2>&1 || echo "sample 256 failed"
run() {  # name seconds stack depth_factor
  timeout "$2" lfcvr session --stack "$3" --backend cuda --size 1280x720 --fps 60 --frames 240 \
    --cameras 256 --idle 50% --cache-size 4GB --depth-factor "$4" -q --out "$OUT/$1" \
    >"$OUT/$1.log" 2>&1 || echo "$1: FAILED $(tail -2 "$OUT/$1.log")"
}
for d in 0 4; do  # STACKS="s256" for a short run
  for s in ${STACKS:-s256 s512}; do run ${s}_d$d 150 /tmp/$s.tif $d; done
done
echo "GPU: $(cat "$OUT/gpu.txt")"
printf "%-10s %8s %8s %8s %8s %9s %8s %8s %8s\n" run ssim min object prevobj below lf_ms frame_ms vtk_ms
for d in "$OUT"/*/summary.json; do
  python3 - "$d" <<'PY'
import json, sys, os
j = json.load(open(sys.argv[1]))["summary"]
n = os.path.basename(os.path.dirname(sys.argv[1]))
print(f"{n:10s} {j['mean_ssim']:8.4f} {j['min_ssim']:8.4f} {j.get('mean_object_ssim', 0):8.4f} "
      f"{j.get('mean_preview_object_ssim', 0):8.4f} {j['frames_below_preview_by_0.01']:4d}/{j['frames_after_fallback']:<4d}"
      f"{j['median_light_field_ms']:8.3f} {j['median_frame_ms']:8.3f} {j['median_vtk_full_ms']:8.3f}")
PY
done
