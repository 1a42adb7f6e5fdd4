# Benchmarks: measurement programs and the code only they use, apart from the product
# libraries. Added only with LFC_BUILD_BENCHMARKS (a build without it compiles none of
# this: tests/arch checks it). Their numbers are recorded in docs/.

# lfc_bench: the strategy benchmark, its pixel-free light fields, the page-query program.
add_subdirectory(cache)

# Page testing and CPU ray sampling timings at 1280x720 (see the file comment).
add_executable(lfc_bench_lightfield lightfield/bench_lightfield.cpp)
target_link_libraries(lfc_bench_lightfield PRIVATE lfc_core)
lfc_target_defaults(lfc_bench_lightfield)

if(LFC_HAVE_CUDA)
  # `lfcvr bench gpu`: the CUDA backend's rows with their ceilings (docs/benchmarks.md).
  # and `lfcvr bench strategies --backend cuda`: GPU page tests and the device page cache.
  add_library(lfc_cuda_bench cuda/bench_gpu.cu cuda/bench_strategies_backend.cu)
  target_link_libraries(lfc_cuda_bench PUBLIC lfc_cuda lfc_bench)
  target_compile_options(lfc_cuda_bench PRIVATE
    $<$<COMPILE_LANGUAGE:CUDA>:--expt-relaxed-constexpr -Xcudafe=--diag_suppress=20012 -lineinfo>)
endif()
