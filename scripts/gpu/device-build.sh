#!/usr/bin/env bash
# Run ON THE GPU MACHINE (device tool, carry .devdeps): configures and builds lfc_core +
# lfc_cuda + the lfcvr command line without VTK, Qt or libtiff, and the GPU tests (one
# target per tests/cuda/*_test.cpp). Extra arguments are passed to cmake --build.
set -euo pipefail
cd "$(dirname "$0")/../.."
deps=$PWD/.devdeps
cmake -S . -B build-gpu -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DLFC_WITH_IO=OFF -DLFC_WITH_VTK=OFF -DLFC_WITH_QT=OFF -DLFC_WITH_CUDA=ON \
  -DCMAKE_CUDA_ARCHITECTURES=90 -DLFC_CUDA_RESOURCE_REPORT=ON \
  -DLFC_GLM_INCLUDE_DIR=$deps/include -DLFC_JSON_INCLUDE_DIR=$deps/include \
  -DLFC_CLI11_INCLUDE_DIR=$deps/include -DLFC_GTEST_SOURCE_DIR=$deps/googletest >/dev/null
targets=(lfcvr)
for t in tests/cuda/*_test.cpp; do targets+=("cuda_$(basename "$t" .cpp)"); done
cmake --build build-gpu -j "$(nproc)" --target "${targets[@]}" "$@"
