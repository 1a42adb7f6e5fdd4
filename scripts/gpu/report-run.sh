#!/usr/bin/env bash
# ON THE GPU MACHINE (device tool, carry .devkit): `lfcvr report` of the synthetic
# 1024x1024x256 stack at 1280x720 with the CUDA backend (docs/report.md, "GPU"). The kit is
# built here by scripts/gpu/make-kit.sh.
# Writes $OUT/report-gpu/ (report.html, frames.csv, summary.json, images/) and its time.
set -uo pipefail
source "$(dirname "$0")/kit-env.sh"
lfcvr sample --out /tmp/s1024.tif --size 1024x1024x256 >/dev/null || { echo "sample failed"; exit 1; }
start=$(date +%s)
timeout 540 lfcvr report --stack /tmp/s1024.tif --size 1280x720 --backend cuda --cache-size 4GB \
  --out "$OUT/report-gpu" >"$OUT/report-gpu.log" 2>&1
echo "report rc=$? in $(( $(date +%s) - start )) s on $(cat "$OUT/gpu.txt")"
tail -60 "$OUT/report-gpu.log"
