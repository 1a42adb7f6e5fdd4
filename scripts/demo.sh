#!/usr/bin/env bash
# README command 1: installs dependencies, builds lfcvr, makes the default synthetic stack
# (out/sample_stack.tif, kept if it exists) and renders it at full resolution and as the
# fast preview from four orbit angles with both VTK ray casters into out/demo/, then prints
# a table of the images with their render times. Rendering needs an X display (VTK here is
# built for X only): without DISPLAY the script runs its own Xvfb. Safe to run repeatedly.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build --target lfcvr -j "$(nproc)"
lfcvr=build/app/lfcvr

mkdir -p out/demo
stack=out/sample_stack.tif
if [ -f "$stack" ]; then
  echo "demo: using the existing $stack"
else
  "$lfcvr" sample --out "$stack"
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

size=512x512
rows=()
for mapper in gpu cpu; do
  for az in 30 120 210 300; do
    for quality in full preview; do
      name=$(printf "%s_%s_az%03d.png" "$quality" "$mapper" "$az")
      # Three frames: the first also uploads the volume and compiles shaders; the warm
      # time is the mean of the other two.
      log=$("$lfcvr" render --stack "$stack" --out "out/demo/$name" --size "$size" \
        --azimuth "$az" --elevation 25 --distance 2.6 --quality "$quality" --mapper "$mapper" --repeat 3 --quiet)
      first=$(sed -n 's/.*first frame \([0-9.]*\) s.*/\1/p' <<<"$log")
      warm=$(sed -n 's/.*then \([0-9.]*\) s mean.*/\1/p' <<<"$log")
      rows+=("$name|$mapper|$quality|$az|$first|$warm")
      echo "demo: out/demo/$name  ($mapper, $quality, warm ${warm} s)"
    done
  done
done

echo
echo "Renders of $stack ($size, elevation 25, distance 2.6 R; Mesa llvmpipe unless a GPU is present):"
printf "  %-26s %-6s %-8s %8s %12s %10s %9s\n" file mapper quality azimuth "first [s]" "warm [s]" speedup
declare -A full_warm
for r in "${rows[@]}"; do
  IFS='|' read -r name mapper quality az first warm <<<"$r"
  [ "$quality" = full ] && full_warm["$mapper$az"]=$warm
done
for r in "${rows[@]}"; do
  IFS='|' read -r name mapper quality az first warm <<<"$r"
  speed=""
  if [ "$quality" = preview ]; then
    speed=$(awk -v f="${full_warm[$mapper$az]}" -v p="$warm" 'BEGIN { if (p > 0) printf "%.1fx", f / p }')
  fi
  printf "  %-26s %-6s %-8s %8s %12s %10s %9s\n" "$name" "$mapper" "$quality" "$az" "$first" "$warm" "$speed"
done
echo
echo "demo: the images are in $(pwd)/out/demo/"
