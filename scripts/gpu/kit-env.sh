# Sourced by the device scripts (engine-run.sh, viewer-run.sh, report-run.sh) on the GPU
# machine: the repository root as working folder, $OUT, the kit's programs unpacked and its
# environment (Xvfb with GLX on the NVIDIA driver, PATH), the card in $OUT/gpu.txt.
# The kit is made here by scripts/gpu/make-kit.sh.
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
OUT=${OUT:-$PWD/out}
mkdir -p "$OUT"
[ -f .devkit/bin.tar.xz ] && tar -C .devkit -xJf .devkit/bin.tar.xz
source .devkit/on-device.sh
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >"$OUT/gpu.txt" 2>&1
