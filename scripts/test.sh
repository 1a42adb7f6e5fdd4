#!/usr/bin/env bash
# README command 2: installs dependencies, builds everything and runs the whole test
# suite, then the reader tests again under AddressSanitizer + UBSan. Needs no GPU; GPU
# tests skip cleanly without one. Safe to run repeatedly (builds are incremental).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 900

# The reader faces hostile files: run its tests again with sanitizers.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DLFC_SANITIZE=ON \
  -DLFC_WITH_VTK=OFF -DLFC_WITH_QT=OFF -DLFC_WITH_CUDA=OFF >/dev/null
cmake --build build-asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -L '^(core|io)$' --timeout 900
echo "lfcvr: all tests passed"
