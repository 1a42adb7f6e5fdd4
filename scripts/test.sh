#!/usr/bin/env bash
# README command 2: installs dependencies, builds everything and runs the whole test
# suite, then the tests of everything but VTK, Qt and CUDA again under AddressSanitizer +
# UBSan. Needs no GPU; GPU tests skip cleanly without one. Safe to run repeatedly (builds
# are incremental).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/deps.sh
jobs=$(nproc)

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j "$jobs"
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 900

# The reader faces hostile files, the engine's loop runs on threads, the CLI parses what
# users type: their tests again with sanitizers (no VTK, so the engine's CPU backend and
# the CLI's no-display commands): 381 tests in 3.8 min here, of which 2 min are the tests
# beyond core and io.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=Debug -DLFC_SANITIZE=ON \
  -DLFC_WITH_VTK=OFF -DLFC_WITH_QT=OFF -DLFC_WITH_CUDA=OFF >/dev/null
cmake --build build-asan -j "$jobs"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" --timeout 900 \
  -L '^(core|io|engine|distributed|app)$'
echo "lfcvr: all tests passed"
