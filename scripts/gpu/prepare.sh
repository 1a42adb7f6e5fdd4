#!/usr/bin/env bash
# Run HERE before a device call: the GPU machine has CUDA, CMake and ninja but none of the
# header-only libraries core needs, nor GoogleTest. This copies Debian's copies of them
# into .devdeps/ (git-ignored, never committed) for the device call to carry.
set -euo pipefail
cd "$(dirname "$0")/../.."
rm -rf .devdeps && mkdir -p .devdeps/include
cp -r /usr/include/glm /usr/include/nlohmann /usr/include/CLI .devdeps/include/
cp -r /usr/src/googletest .devdeps/googletest
du -sh .devdeps
