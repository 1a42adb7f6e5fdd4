#!/usr/bin/env bash
# ON THE GPU MACHINE (device tool, carry .devkit and .devdata; kit from scripts/gpu/make-kit.sh):
# the viewer's test suite with VTK on the GPU (its 50 ms event-loop bound is checked where
# OpenGL is hardware), then the viewer replaying an orbit of the synthetic 1024x1024x256
# stack at 1280x720 — with the engine, then plain VTK full resolution on the same views
# (--baseline) — at the trace's own pace (60 fps) and as fast as it goes. Table last.
set -uo pipefail
source "$(dirname "$0")/kit-env.sh"
timeout 240 viewer_viewer_test >"$OUT/viewer_test.log" 2>&1
echo "viewer_viewer_test rc=$? $(grep -E '^\[  (PASSED|FAILED) |latency' "$OUT/viewer_test.log" | tr '\n' ' ')"
lfcvr sample --out /tmp/s1024.tif --size 1024x1024x256 >/dev/null 2>&1 || echo "sample 1024 failed"
lfcvr trace generate --kind orbit --frames 240 --fps 60 --speed 45 --elevation-speed 5 \
  --out /tmp/orbit.json >/dev/null
view() {  # name rate seconds extra...
  local name=$1 rate=$2 limit=$3; shift 3
  timeout "$limit" lfcvr-view /tmp/s1024.tif --size 1280x720 --cameras 256 --backend cuda \
    --cache-size 4GB --play /tmp/orbit.json --play-rate "$rate" --play-delay 8 --quit \
    --no-dialogs --window-shot "$OUT/$name.png" "$@" >"$OUT/$name.log" 2>&1
  echo "$name rc=$?"
}
view viewer_pace1 1 150 --baseline --screenshot "$OUT/viewer_pace1_frame.png"
view viewer_fast 0 120 --sources
echo "GPU: $(cat "$OUT/gpu.txt")"
grep -h "^replay" "$OUT"/viewer_pace1.log "$OUT"/viewer_fast.log | sed 's/^/  /'
