#!/usr/bin/env bash
# The ONE command a device call runs (see docs/benchmarks.md): builds core + cuda + lfcvr +
# the GPU tests, runs the GPU tests and `lfcvr bench gpu`, keeps the logs under $OUT and
# prints a short table last. Usage on the device (after scripts/gpu/prepare.sh here):
#   cd .devsrc && bash scripts/gpu/device-run.sh [--quick]
set -uo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-$PWD/out}
mkdir -p "$OUT"
quick=""
[[ "${1:-}" == "--quick" ]] && quick="--quick"
t0=$(date +%s)
nvidia-smi --query-gpu=name,driver_version,memory.total,memory.used,clocks.sm,clocks.max.sm,clocks.max.mem,pcie.link.gen.current,pcie.link.width.current \
  --format=csv >"$OUT/gpu.txt" 2>&1
if ! bash scripts/gpu/device-build.sh >"$OUT/build.log" 2>&1; then
  grep -E "error|Error" "$OUT/build.log" | head -40
  tail -20 "$OUT/build.log"
  echo "device-run: BUILD FAILED"
  exit 1
fi
t1=$(date +%s)
# The render kernel's machine code and resource use, for the notes.
{
  grep -A3 "Compiling entry.*\(render_tile_kernel\|frame_prep_kernel\|level_kernel\|lists_kernel\|ssim_tiles\|scatter_pages\|composite_kernel\)" "$OUT/build.log" |
    grep -E "entry|Used|spill" | sed -E 's/.*entry function .(_Z[^ ]*).*/\1/; s/_ZN[0-9A-Za-z_]*_cu_[0-9a-f]*//' || true
  if command -v cuobjdump >/dev/null; then
    cuobjdump -sass build-gpu/cuda/CMakeFiles/lfc_cuda.dir/lightfield/ray_sampling.cu.o >"$OUT/ray_sampling.sass"
    for k in render_tile_kernel; do
      awk -v k="$k" '$0 ~ "Function : .*"k {f=1; next} /Function : /{f=0} f' "$OUT/ray_sampling.sass" >"$OUT/$k.sass"
      echo "$k (exact) SASS instructions: $(grep -cE '^ +/\*[0-9a-f]{4}\*/' "$OUT/$k.sass")"
      grep -oE "(LDG|LDL|STL|LDS|STG)[.A-Z0-9]*" "$OUT/$k.sass" | sort | uniq -c | tr '\n' ' '
      echo
    done
    # The device tool brings back only a few files: keep the counts, not the listings.
    rm -f "$OUT"/*.sass
  fi
} >"$OUT/kernels.txt" 2>&1

# GPU tests: each binary directly (their printed statistics go to the log).
test_rc=0
: >"$OUT/tests.log"
for t in build-gpu/tests/cuda/cuda_*_test; do
  echo "=== $t" >>"$OUT/tests.log"
  timeout 150 "$t" >>"$OUT/tests.log" 2>&1 || test_rc=1
done
t2=$(date +%s)
timeout 240 ./build-gpu/app/lfcvr bench gpu $quick --json "$OUT/bench.json" >"$OUT/bench.txt" 2>&1
bench_rc=$?
t3=$(date +%s)

# What bounds the render: Nsight Compute on the full-aperture, all-resident frame through
# device lists. Launch order of bench_lf_render with --repeats 1 (3 warm-ups + 1 per
# variant): per aperture render_tile_kernel runs 4x host-all, 4x host-half, 4x device-all,
# 4x device-half (16); full aperture is the third.
: >"$OUT/ncu.txt"
# LFC_SKIP_NCU=1 leaves the profile out (a short call: tests, memcheck and bench only).
if command -v ncu >/dev/null && [[ -z "$quick" && -z "${LFC_SKIP_NCU:-}" ]]; then
  for spec in "render_tile_kernel:40"; do
    echo "=== ${spec%%:*} launch $((${spec##*:} + 1))" >>"$OUT/ncu.txt"
    timeout 120 ncu --kernel-name-base mangled -k "regex:${spec%%:*}" --launch-skip "${spec##*:}" \
      --launch-count 1 --section SpeedOfLight --section Occupancy --section LaunchStats \
      --section WarpStateStats --section ComputeWorkloadAnalysis --section InstructionStats \
      --section MemoryWorkloadAnalysis --section SchedulerStats \
      ./build-gpu/app/lfcvr bench gpu --groups render --repeats 1 >>"$OUT/ncu.txt" 2>&1
  done
fi
# Memory errors and races in the kernels the tests drive.
if command -v compute-sanitizer >/dev/null && [[ -z "$quick" ]]; then
  for f in "cuda_compositor_test:*" "cuda_ssim_test:*MatchesCpu*" \
    "cuda_page_cache_test:*Bookkeeping*:*FailedRead*" \
    "cuda_ray_sampling_test:*MatchesCpu*:*Pipeline*:*DeviceTileLists*:*DeviceLists*" \
    "cuda_page_testing_test:*QueryBatches*"; do
    bin=${f%%:*}
    filt=${f#*:}
    echo "=== compute-sanitizer memcheck $bin $filt" >>"$OUT/tests.log"
    timeout 150 compute-sanitizer --tool memcheck --error-exitcode 9 "build-gpu/tests/cuda/$bin" \
      --gtest_filter="$filt" --gtest_brief=1 >>"$OUT/tests.log" 2>&1 || {
      echo "memcheck FAILED: $bin (rc $?)" >>"$OUT/tests.log"
      test_rc=1
    }
  done
fi
t4=$(date +%s)

# The table last-but-one and the test summary last (the reply carries only the tail).
echo "== bench (rc $bench_rc)"
cat "$OUT/bench.txt"
echo "== kernels"; cat "$OUT/kernels.txt" | tail -16
echo "== ncu (full aperture, all resident, device lists)"
grep -E "^=== |Duration|Executed Ipc A|Issue Slots Busy|Memory Throughput|L1/TEX Hit|Achieved Occupancy|Theoretical Occupancy|Executed Instructions  |Registers Per|Block Limit Reg|==ERR" "$OUT/ncu.txt" | head -40
echo "== sanitizer"
grep -E "^=== compute|ERROR SUMMARY|memcheck FAILED" "$OUT/tests.log"
echo "== tests (rc $test_rc)"
grep -E "^\[  (PASSED|FAILED) |^\[==========\] [0-9]+ tests? from .* ran|^    |Failure|Expected|Which is|actual|error" "$OUT/tests.log" | head -60
echo "== time: build $((t1 - t0)) s, tests $((t2 - t1)) s, bench $((t3 - t2)) s, profile+sanitizer $((t4 - t3)) s"
cat "$OUT/gpu.txt"
[[ $test_rc == 0 && $bench_rc == 0 ]]
