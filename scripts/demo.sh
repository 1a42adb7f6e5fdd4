#!/usr/bin/env bash
# README command 1: installs dependencies, builds lfcvr and its viewer, makes the default
# synthetic stack (out/sample_stack.tif, kept if it exists) and opens it in the viewer
# (`lfcvr view`) when there is a display. Without one it runs the LFCVR loop headless
# (`lfcvr session`): from nothing but the stack, a 2.4-second orbit with two 2-second rests
# is replayed through the engine (the full frame at rest, the fallback light field, pages
# rendered at idle time by probability into the cache, every frame composed per pixel from
# full volume, cached light field, fallback and preview), then every frame is scored by
# SSIM against VTK's full-resolution frame. The idle time is 24 pages of texels per frame
# on the model clock, so the run is the same on every machine (on Mesa a wall-clock share
# of a 40 ms frame renders one fallback image at most); --idle 50% gives the wall clock.
# Results under out/demo/session/ (frames.csv, summary.md/json,
# and the PNGs of every 20th frame); the table is printed last; then the viewer replays the
# same trace on the script's own Xvfb and saves a screenshot of its window
# (out/demo/viewer.png). Rendering needs an X display (VTK here is built for X only).
# Safe to run repeatedly.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
targets="lfcvr"
grep -q '^LFC_WITH_QT:BOOL=ON' build/CMakeCache.txt && targets="lfcvr lfcvr-view"
cmake --build build --target $targets -j "$(nproc)"
lfcvr=build/app/lfcvr

mkdir -p out/demo
stack=out/sample_stack.tif
if [ -f "$stack" ]; then
  echo "demo: using the existing $stack"
else
  "$lfcvr" sample --out "$stack"
fi

if [ -n "${DISPLAY:-}" ] && [ -x build/app/lfcvr-view ]; then
  echo "demo: opening $stack in the viewer (drag to orbit, wheel to zoom, H for the HUD,"
  echo "      S for source colours; Help > Keys lists the rest)"
  exec "$lfcvr" view "$stack"
fi

xvfb_pid=""
cleanup() { [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null || true; }
trap cleanup EXIT
if [ -z "${DISPLAY:-}" ]; then
  # -displayfd: the server picks a free display number and writes it once it listens.
  fd_file=$(mktemp)
  Xvfb -displayfd 3 -screen 0 1280x1024x24 -nolisten tcp -noreset 3>"$fd_file" 2>/dev/null &
  xvfb_pid=$!
  for _ in $(seq 200); do
    [ -s "$fd_file" ] && break
    kill -0 "$xvfb_pid" 2>/dev/null || { echo "demo: Xvfb failed to start" >&2; exit 1; }
    sleep 0.1
  done
  [ -s "$fd_file" ] || { echo "demo: Xvfb did not report a display" >&2; exit 1; }
  export DISPLAY=":$(tr -dc 0-9 <"$fd_file")"
  rm -f "$fd_file"
  echo "demo: rendering on a private Xvfb, DISPLAY=$DISPLAY"
fi

# No display: the loop headless, scored against full resolution.
"$lfcvr" session --stack "$stack" --size 320x180 --cameras 128 --frames 60 \
  --idle 24pages --out out/demo/session --images-every 20
if [ -x build/app/lfcvr-view ]; then
  # The viewer on the same stack and trace, on the private display: a window screenshot.
  "$lfcvr" view "$stack" --size 320x180 --cameras 128 --play out/demo/session/trace.json \
    --quit --no-dialogs --window-shot out/demo/viewer.png --screenshot out/demo/viewer_frame.png |
    grep '^replay' || echo "demo: the viewer replay failed (see above)" >&2
fi
echo
echo "demo: out/demo/session/summary.md, frames.csv and images/ (composed, source-colour and"
echo "      full-resolution PNGs of every 20th frame) are in $(pwd)/out/demo/session/;"
echo "      the viewer's window after replaying the same trace: out/demo/viewer.png"
